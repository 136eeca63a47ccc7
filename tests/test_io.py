"""Scan files: our .npz layout, foreign PCD/PLY files, bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from repro import io, paths
from repro.cli import main
from repro.scene import SceneConfig, simulate

REAL = paths.data_dir() / "real"


@pytest.fixture(scope="module")
def scan():
    return simulate(3, SceneConfig(n_objects=4))


def test_npz_round_trip(scan, tmp_path):
    f = io.save_npz(scan, tmp_path / "s.npz")
    back = io.load_scan(f)
    assert back.points.tobytes() == scan.points.tobytes()
    assert back.intrinsics == scan.intrinsics
    np.testing.assert_array_equal(back.T_world_camera, scan.T_world_camera)
    for k in io.LABEL_KEYS:
        np.testing.assert_array_equal(back.labels[k], scan.labels[k])
    assert back.meta["seed"] == 3 and len(back.meta["objects"]) == 4


def test_cli_simulate_writes_the_documented_layout(tmp_path, capsys):
    out = tmp_path / "scan.npz"
    assert main(["simulate", "--seed", "5", "--objects", "3", "--out", str(out)]) == 0
    with np.load(out) as z:
        assert z["points"].shape == (424, 512, 3) and z["points"].dtype == np.float32
        assert z["intrinsics"].shape == (6,)
        assert z["intrinsics"][4:].tolist() == [512, 424]
        assert z["T_world_camera"].shape == (4, 4)
        for k, dt in (("object_id", np.int32), ("surface_id", np.int32),
                      ("surface_primitive", np.int8), ("object_primitive", np.int8)):
            assert z[k].shape == (424, 512) and z[k].dtype == dt
        assert set(np.unique(z["object_id"])) == {-1, 0, 1, 2}
        assert set(np.unique(z["surface_primitive"])) <= {-1, 0, 1, 2, 3}
        assert z["rgb"].shape == (424, 512, 3)
        assert len(json.loads(str(z["meta"]))["objects"]) == 3
        # invalid pixels are NaN and carry no label
        invalid = ~np.isfinite(z["points"]).all(-1)
        assert invalid.any() and (z["object_id"][invalid] == -1).all()


@pytest.mark.parametrize("args, msg", [
    (["--objects", "-2"], "n_objects must be >= 0"),
    (["--seed", "-1"], "seed must be a non-negative integer"),
])
def test_cli_bad_input_is_one_clear_line(tmp_path, capsys, args, msg):
    out = tmp_path / "x.npz"
    assert main(["simulate", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert not out.exists()


def test_console_script_runs(tmp_path):
    exe = paths.ROOT / ".venv" / "bin" / "repro"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "repro.cli"]
    r = subprocess.run([*cmd, "simulate", "--objects", "2", "--no-rgb", "--out", str(tmp_path / "a.npz")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout


def test_corrupt_and_missing_files(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(io.ScanFormatError, match="not a readable .npz"):
        io.load_scan(bad)
    with pytest.raises(io.ScanFormatError, match="no such file"):
        io.load_scan(tmp_path / "none.npz")
    other = tmp_path / "x.txt"
    other.write_text("1 2 3")
    with pytest.raises(io.ScanFormatError, match="unknown scan type"):
        io.load_scan(other)
    np.savez(tmp_path / "nopoints.npz", depth=np.zeros(3))
    with pytest.raises(io.ScanFormatError, match="no 'points'"):
        io.load_scan(tmp_path / "nopoints.npz")
    np.savez(tmp_path / "nan.npz", points=np.full((4, 5, 3), np.nan, np.float32))
    with pytest.raises(io.ScanFormatError, match="no valid"):
        io.load_scan(tmp_path / "nan.npz")
    broken = tmp_path / "broken.pcd"
    broken.write_text("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\nPOINTS 10\nDATA binary\n")
    with pytest.raises(io.ScanFormatError):
        io.load_scan(broken)


def test_bad_shapes_rejected():
    with pytest.raises(io.ScanFormatError, match="points must be"):
        io.Scan(points=np.zeros((4, 4)))
    with pytest.raises(io.ScanFormatError, match="label object_id"):
        io.Scan(points=np.zeros((4, 5, 3)), labels={"object_id": np.zeros((4, 4))})


@pytest.mark.parametrize("name", ["milk_cartoon_all_small_clorox.pcd", "table_scene_mug_stereo_textured.pcd"])
def test_real_organized_pcd_keeps_its_grid(name):
    s = io.load_scan(REAL / name)
    assert s.organized and s.points.shape == (480, 640, 3)
    assert 0.2 < s.valid.mean() < 1.0          # large invalid regions, kept as NaN
    assert s.rgb is not None and s.rgb.shape == (480, 640, 3)
    assert not s.has_ground_truth


def test_unorganized_ply_and_pcd(tmp_path):
    import open3d as o3d

    pts = np.random.default_rng(0).uniform(-1, 1, (500, 3))
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    for ext in ("ply", "pcd"):
        f = tmp_path / f"c.{ext}"
        o3d.io.write_point_cloud(str(f), pc)
        s = io.load_scan(f)
        assert not s.organized and s.points.shape == (500, 3)
        np.testing.assert_allclose(s.points, pts, atol=1e-6)


def test_organized_npz_without_truth(tmp_path):
    pts = np.random.default_rng(0).uniform(0.5, 2, (6, 7, 3)).astype(np.float32)
    io.save_npz(io.Scan(points=pts), tmp_path / "p.npz")
    s = io.load_scan(tmp_path / "p.npz")
    assert s.organized and s.intrinsics is None and not s.has_ground_truth
