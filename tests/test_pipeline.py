"""The public entry points: repro.pipeline.approximate and repro approximate."""

import json

import numpy as np
import open3d as o3d
import pytest

from repro import io, network, paths
from repro.cli import build_parser, main
from repro.pipeline import PipelineConfig, approximate
from repro.scene import SceneConfig, simulate
from repro.data.segments import DataConfig, build_split, train_seed_list


@pytest.fixture(scope="module")
def small_net(tmp_path_factory):
    """A quickly trained network (a few scenes, a few epochs): enough to exercise the pipeline."""
    import os

    build = tmp_path_factory.mktemp("build")
    old = os.environ.get("REPRO_BUILD")
    os.environ["REPRO_BUILD"] = str(build)
    try:
        cfg = DataConfig(n_train_scenes=12, n_val_scenes=0)
        g, y, _ = build_split(train_seed_list(cfg), cfg, progress=False)
        net, _ = network.train(g, y, network.TrainConfig(epochs=4), progress=False)
    finally:
        if old is None:
            os.environ.pop("REPRO_BUILD")
        else:
            os.environ["REPRO_BUILD"] = old
    f = network.save(net, build / "small.pt")
    return net, f


def test_approximate_simulated_scan(small_net):
    net, _ = small_net
    scan = simulate(1_000_003, SceneConfig(n_objects=4))
    res = approximate(scan, net)
    assert len(res.objects) == 4
    d = res.to_dict()
    json.dumps(d)                                        # serializable
    for o in d["objects"]:
        assert o["primitive"] in ("hexahedron", "cylinder", "sphere")
        assert set(o["likelihoods"]) == {"hexahedron", "cylinder", "sphere"}
        assert abs(sum(o["likelihoods"].values()) - 1) < 1e-3
        assert len(o["center"]) == 3 and o["points"] > 0 and o["fit"]["type"] == o["primitive"]
        assert o["grasps"], "every object gets grasp candidates"
        for g in o["grasps"]:
            assert abs(np.linalg.norm(g["approach"]) - 1) < 1e-6 and abs(np.linalg.norm(g["closing"]) - 1) < 1e-6
            assert abs(np.dot(g["approach"], g["closing"])) < 1e-6
            assert g["width"] > 0 and g["rule"]
    assert res.timings["total"] > 0


def test_cli_approximate_npz_pcd_ply(small_net, tmp_path, capsys):
    _, model = small_net
    scan_file = tmp_path / "s.npz"
    assert main(["simulate", "--seed", "9", "--objects", "3", "--out", str(scan_file)]) == 0
    out = tmp_path / "r.json"
    assert main(["approximate", str(scan_file), "--model", str(model), "--out", str(out)]) == 0
    assert len(json.loads(out.read_text())["objects"]) == 3
    # with our box fallback every object that gets its box's grasps says so; the others are unchanged
    out_fb = tmp_path / "r_fb.json"
    assert main(["approximate", str(scan_file), "--model", str(model), "--out", str(out_fb), "--box-fallback"]) == 0
    for a, b in zip(json.loads(out.read_text())["objects"], json.loads(out_fb.read_text())["objects"]):
        assert ("grasps_from" in b) == (not any(g["feasible"] for g in a["grasps"]) and
                                        any(g["feasible"] for g in b["grasps"]))
        if "grasps_from" not in b:
            assert a["grasps"] == b["grasps"]
    # the JSON names the additions that made its grasps (none: the paper's rules)
    assert json.loads(out.read_text())["grasp_additions"] == []
    assert json.loads(out_fb.read_text())["grasp_additions"] == ["box fallback"]
    out_ly = tmp_path / "r_ly.json"
    assert main(["approximate", str(scan_file), "--model", str(model), "--out", str(out_ly), "--box-fallback",
                 "--lying-from-above"]) == 0
    assert json.loads(out_ly.read_text())["grasp_additions"] == ["box fallback", "lying cylinder from above"]
    # the same scan as an unorganized PLY written by another tool (Open3D)
    scan = io.load_scan(scan_file)
    pts = scan.points.reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)][::2].astype(np.float64)
    ply = tmp_path / "s.ply"
    o3d.io.write_point_cloud(str(ply), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)))
    out2 = tmp_path / "r2.json"
    assert main(["approximate", str(ply), "--model", str(model), "--out", str(out2)]) == 0
    assert len(json.loads(out2.read_text())["objects"]) == 3
    # a real organized PCD (floor support, tilted camera)
    out3 = tmp_path / "r3.json"
    real = paths.data_dir() / "real" / "table_scene_mug_stereo_textured.pcd"
    # (the paper's split: our convexity split cuts this stereo mug into rim, wall and handle, chapter 2)
    assert main(["approximate", str(real), "--model", str(model), "--split", "euclidean", "--out", str(out3)]) == 0
    objs = json.loads(out3.read_text())["objects"]
    assert max(o["points"] for o in objs) > 10000          # the mug
    # scenes of the compact mOSD copy: an organized one and one whose original was unorganized
    for scene in ("learn0", "test43"):
        out4 = tmp_path / f"{scene}.json"
        f = paths.data_dir() / "real" / "mosd" / f"{scene}.npz"
        assert main(["approximate", str(f), "--model", str(model), "--out", str(out4)]) == 0
        assert len(json.loads(out4.read_text())["objects"]) >= 2


def test_cli_approximate_bad_input(small_net, tmp_path, capsys):
    _, model = small_net
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"junk")
    out = tmp_path / "r.json"
    out.write_text('{"objects": "good results"}')
    assert main(["approximate", str(bad), "--model", str(model), "--out", str(out)]) == 2
    assert "not a readable .npz" in capsys.readouterr().err
    assert out.read_text() == '{"objects": "good results"}'  # a failed run leaves the old file alone
    good = tmp_path / "good.npz"
    assert main(["simulate", "--seed", "3", "--objects", "2", "--out", str(good)]) == 0
    assert main(["approximate", str(good), "--model", str(tmp_path / "none.pt"), "--out", str(out)]) == 2
    assert "no such model file" in capsys.readouterr().err


def test_pipeline_config_checked():
    with pytest.raises(ValueError, match="unknown fusion"):
        PipelineConfig(fusion="vote")


def test_cli_never_trains_silently_and_checks_the_input_first(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("REPRO_BUILD", str(tmp_path / "empty-build"))
    scan_file = tmp_path / "s.npz"
    assert main(["simulate", "--seed", "9", "--objects", "2", "--out", str(scan_file)]) == 0
    capsys.readouterr()
    assert main(["approximate", str(scan_file), "--out", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err       # the default on a simulated scan: chapter 3's network
    assert "repro train" in err and "--real" not in err and err.count("\n") == 1
    assert main(["approximate", str(scan_file), "--network", "real", "--out", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err
    assert "repro train --real" in err and "minutes" in err and err.count("\n") == 1
    recording = tmp_path / "s.ply"          # the same points as a foreign file: a recording
    pts = io.load_scan(scan_file).points.reshape(-1, 3)
    o3d.io.write_point_cloud(str(recording), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
        pts[np.all(np.isfinite(pts), axis=1)].astype(np.float64))))
    assert main(["approximate", str(recording), "--out", str(tmp_path / "r.json")]) == 2
    assert "repro train --real" in capsys.readouterr().err               # the default on a recording
    assert not (tmp_path / "empty-build" / "models").exists()          # nothing was trained
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"junk")
    assert main(["approximate", str(bad), "--out", str(tmp_path / "r.json")]) == 2
    assert "not a readable .npz" in capsys.readouterr().err            # the input, not the model


def test_cli_names_millimetres_and_truncated_files(small_net, tmp_path, capsys):
    _, model = small_net
    scan = simulate(5, SceneConfig(n_objects=2))
    pts = scan.points.reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)].astype(np.float64)
    mm = tmp_path / "mm.ply"
    o3d.io.write_point_cloud(str(mm), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts * 1000)))
    for cmd in (["approximate", str(mm), "--model", str(model)], ["segment", str(mm)]):
        assert main([*cmd, "--out", str(tmp_path / "o")]) == 2
        assert "millimetres" in capsys.readouterr().err
    ok = tmp_path / "ok.ply"
    o3d.io.write_point_cloud(str(ok), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)))
    cut = tmp_path / "cut.ply"
    cut.write_bytes(ok.read_bytes()[:400])                             # the header and a few points
    assert main(["approximate", str(cut), "--model", str(model), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "truncated" in err and "Traceback" not in err


def test_warm_pipeline_gives_what_approximate_gives(small_net, tmp_path):
    from repro.pipeline import Pipeline

    def without_timings(result):
        d = result.to_dict()
        d.pop("timings_ms")
        return d

    net = small_net[0]
    scans = [simulate(s, SceneConfig(n_objects=3)) for s in (11, 12)]
    io.save_npz(scans[1], tmp_path / "b.npz")
    cfg = PipelineConfig()
    pipe = Pipeline(net, cfg)
    got = list(pipe.frames([scans[0], tmp_path / "b.npz"]))
    assert [without_timings(r) for r in got] == [without_timings(approximate(s, net, cfg)) for s in scans]
    assert got[0].objects and pipe.net is net
    with pytest.raises(io.ScanFormatError, match="no such file"):
        Pipeline(net, warm_up=False).file(tmp_path / "missing.npz")


def test_cli_runs_recordings_with_the_real_network_and_its_step_2(small_net, tmp_path, monkeypatch, capsys):
    """``--network auto`` takes the network for real recordings, and step 2 at the angle it learnt with, for
    a recording; chapter 3's network and chapter 2's angle for a simulated scan."""
    from repro import real_training
    from repro.segmentation import SegmentationConfig

    net, _ = small_net
    monkeypatch.setattr(real_training, "default_real_model", lambda train=False: net)
    monkeypatch.setattr("repro.pipeline.default_model", lambda *a, **k: net)
    scan_file, recording = tmp_path / "s.npz", tmp_path / "s.ply"
    assert main(["simulate", "--seed", "4", "--objects", "2", "--out", str(scan_file)]) == 0
    pts = io.load_scan(scan_file).points.reshape(-1, 3)
    o3d.io.write_point_cloud(str(recording), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
        pts[np.all(np.isfinite(pts), axis=1)].astype(np.float64))))
    capsys.readouterr()
    assert main(["approximate", str(recording), "--out", str(tmp_path / "a.json")]) == 0
    out = capsys.readouterr().out
    assert "real recordings" in out and f"step 2 at {real_training.REAL_SCAN_ANGLE:g} degrees" in out
    assert json.loads((tmp_path / "a.json").read_text())["boundary_angle"] == real_training.REAL_SCAN_ANGLE
    assert main(["approximate", str(scan_file), "--out", str(tmp_path / "b.json")]) == 0
    out = capsys.readouterr().out
    assert "simulated scans" in out and f"step 2 at {SegmentationConfig().boundary_angle:g} degrees" in out
    assert real_training.REAL_SCAN_ANGLE != SegmentationConfig().boundary_angle
    helps = [a.help for p in build_parser()._subparsers._group_actions[0].choices.values()
             for a in p._actions if "--boundary-angle" in a.option_strings]
    assert len(helps) == 2 and all(f"{real_training.REAL_SCAN_ANGLE:g} on recordings" in h and
                                   f"{SegmentationConfig().boundary_angle:g} on repro simulate" in h for h in helps)
    assert main(["approximate", str(recording), "--boundary-angle", "15", "--out", str(tmp_path / "c.json")]) == 0
    assert "step 2 at 15 degrees" in capsys.readouterr().out
    assert main(["segment", str(recording), "--boundary-angle", "200", "--out", str(tmp_path / "s.npz")]) == 2
    assert "boundary_angle" in capsys.readouterr().err
    # the desk's band: the learn split's on recordings, chapter 2's on simulated scans, --support-band in
    # millimetres, checked
    assert json.loads((tmp_path / "a.json").read_text())["support_band"] == real_training.REAL_SCAN_BAND
    assert json.loads((tmp_path / "b.json").read_text())["support_band"] == SegmentationConfig().plane_distance
    assert real_training.REAL_SCAN_BAND != SegmentationConfig().plane_distance
    band_helps = [" ".join(a.help.split()) for p in build_parser()._subparsers._group_actions[0].choices.values()
                  for a in p._actions if "--support-band" in a.option_strings]
    assert len(band_helps) == 2 and all(
        f"{1e3 * real_training.REAL_SCAN_BAND:g} on recordings" in h and
        f"{1e3 * SegmentationConfig().plane_distance:g} on repro simulate" in h for h in band_helps)
    assert main(["approximate", str(recording), "--support-band", "3.5", "--out", str(tmp_path / "d.json")]) == 0
    assert json.loads((tmp_path / "d.json").read_text())["support_band"] == 0.0035
    for bad in ("0", "-2", "500"):
        capsys.readouterr()
        assert main(["segment", str(recording), "--support-band", bad, "--out", str(tmp_path / "s.npz")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--support-band is in millimetres" in err[0]
    usage = " ".join((paths.ROOT / "book" / "usage.md").read_text().split())
    assert f"at {real_training.REAL_SCAN_ANGLE:g}°" in usage and f"chapter 2's {SegmentationConfig().boundary_angle:g}°" in usage
    assert f"{1e3 * real_training.REAL_SCAN_BAND:g} mm" in usage and f"{1e3 * SegmentationConfig().plane_distance:g} mm" in usage
