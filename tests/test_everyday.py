"""Everyday-object scenes (YCB meshes): frames, labels, rendering."""

import math

import numpy as np
import pytest

from repro.everyday import (YCB_OBJECTS, EverydayConfig, MeshError, canonical_yaw, label_triangles, load_mesh,
                            simulate_everyday, triangle_normals)
from repro.primitives import NONE, ObjectPrimitive, SurfacePrimitive
from repro.scene import SceneError
from repro.segmentation import segment


def test_labels_from_normals():
    c = math.cos(math.radians(30))
    n = np.array([[1, 0, 0], [0, 0, -1], [c, 0.5, 0], [0.0, 0.6, 0.8]])
    face, surf = label_triangles(n, ObjectPrimitive.HEXAHEDRON, 25.0)
    assert face.tolist() == [0, 5, NONE, NONE]
    assert surf.tolist() == [SurfacePrimitive.RECTANGLE] * 2 + [NONE] * 2
    face, surf = label_triangles(n, ObjectPrimitive.CYLINDER, 25.0)
    assert face.tolist() == [0, 2, 0, NONE]
    assert surf.tolist() == [SurfacePrimitive.CYLINDRICAL_SURFACE, SurfacePrimitive.DISK,
                             SurfacePrimitive.CYLINDRICAL_SURFACE, NONE]


def test_canonical_yaw_turns_a_box_onto_the_axes():
    a = math.radians(27.0)
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * [0.1, 0.05, 0.02]
    tri = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                    [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    n, area = triangle_normals(s @ R.T, tri)
    assert math.degrees(canonical_yaw(n, area)) == pytest.approx(27.0, abs=1e-6)


def test_meshes_load_in_their_own_frame():
    with pytest.raises(MeshError, match="unknown everyday object"):
        load_mesh("YcbPineapple")
    box = load_mesh("YcbCrackerBox")
    assert np.allclose(np.sort(box.extents), [0.072, 0.164, 0.213], atol=0.003)
    assert np.allclose(box.vertices.max(0) + box.vertices.min(0), 0, atol=1e-9)
    for name, prim in YCB_OBJECTS.items():
        m = load_mesh(name)
        n, area = triangle_normals(m.vertices, m.triangles)
        labelled = area[m.surface >= 0].sum() / area.sum()
        assert labelled > 0.75, name               # most of every mesh is a labelled face
        allowed = {SurfacePrimitive.RECTANGLE} if prim == ObjectPrimitive.HEXAHEDRON else \
            {SurfacePrimitive.DISK, SurfacePrimitive.CYLINDRICAL_SURFACE}
        assert set(np.unique(m.surface[m.surface >= 0]).tolist()) == allowed


def test_everyday_scan_is_reproducible_and_labelled_like_simulated_scans():
    cfg = EverydayConfig(n_objects=4)
    a, b = simulate_everyday(3, cfg), simulate_everyday(3, cfg)
    assert np.array_equal(a.points, b.points, equal_nan=True)
    lab = a.labels
    assert set(lab) >= {"object_id", "surface_id", "surface_primitive", "object_primitive"}
    assert sorted(np.unique(lab["object_id"][lab["object_id"] >= 0]).tolist()) == [0, 1, 2, 3]
    for i, d in enumerate(a.meta["objects"]):
        m = lab["object_id"] == i
        assert np.all(lab["object_primitive"][m] == int(YCB_OBJECTS[d["mesh"]]))
        assert d["primitive"] == YCB_OBJECTS[d["mesh"]].label
        sp = lab["surface_primitive"][m]
        assert (sp >= 0).mean() > 0.5
    off = lab["object_id"] < 0
    assert np.all(lab["surface_primitive"][off] == NONE) and np.all(lab["surface_id"][off] == NONE)
    seg = segment(a)
    assert seg.n_objects == 4
    assert np.isfinite(a.points).all(axis=-1).mean() > 0.5


def test_everyday_config_rejects_impossible_values():
    for kw in ({"n_objects": -1}, {"cylinder_share": 1.5}, {"label_angle": 60}, {"scale": 0}):
        with pytest.raises(SceneError):
            EverydayConfig(**kw)
    with pytest.raises(SceneError, match="seed"):
        simulate_everyday(-1)


def test_scale_scales_the_mesh():
    a, b = load_mesh("YcbFoamBrick"), load_mesh("YcbFoamBrick", 25.0, 1.5)
    assert np.allclose(b.extents, 1.5 * a.extents)
    assert np.array_equal(a.surface, b.surface)


def test_mustard_bottle_is_loaded_unlabelled_and_file_frames_map_onto_the_mesh():
    from repro.everyday import GRASP_OBJECTS, MESH_FILE, mesh_file
    from repro.io import open3d, quiet_c_output

    bottle = load_mesh("YcbMustardBottle")
    assert bottle.primitive is None and GRASP_OBJECTS["YcbMustardBottle"] is None
    assert (bottle.surface == -1).all() and (bottle.face == -1).all()
    for name, scale in (("YcbPottedMeatCan", 1.0), ("YcbTomatoSoupCan", 1.5), ("YcbMustardBottle", 1.0)):
        m = load_mesh(name, scale=scale)
        with quiet_c_output():
            v = np.asarray(open3d().io.read_triangle_mesh(str(mesh_file(name, MESH_FILE))).vertices)
        assert np.allclose(m.scale * v @ m.file_rotation.T + m.file_offset, m.vertices, atol=1e-9)
        assert np.allclose((m.vertices.max(0) + m.vertices.min(0)) / 2, 0, atol=1e-12)


def _write_box(path, size=(0.08, 0.05, 0.12), scale=1.0):
    from repro.io import open3d

    o3d = open3d()
    box = o3d.geometry.TriangleMesh.create_box(*(scale * s for s in size))
    assert o3d.io.write_triangle_mesh(str(path), box)
    return path


@pytest.mark.parametrize("case, message", [
    ("millimetres", "millimetres\\? give --scale 0.001"),
    ("not a mesh", "no mesh in it"),
    ("missing", "no such file"),
    ("suffix", "not a mesh file this method reads"),
    ("too wide", "wider than the desk"),
    ("flat", "degenerate mesh"),
])
def test_a_users_mesh_that_cannot_be_used_is_named_in_one_line(tmp_path, case, message):
    from repro.user_mesh import load_mesh_file

    f = {"millimetres": lambda: _write_box(tmp_path / "box.obj", scale=1000),
         "not a mesh": lambda: (tmp_path / "x.obj").write_text("this is no mesh\n") and tmp_path / "x.obj",
         "missing": lambda: tmp_path / "gone.obj",
         "suffix": lambda: (tmp_path / "x.txt").write_text("v 0 0 0\n") and tmp_path / "x.txt",
         "too wide": lambda: _write_box(tmp_path / "desk.obj", size=(2.0, 1.8, 0.1)),
         "flat": lambda: _write_box(tmp_path / "flat.obj", size=(0.1, 0.1, 0.0002)),
         }[case]()
    with pytest.raises(MeshError, match=message):
        load_mesh_file(f)


def test_cli_simulates_and_grasps_a_users_mesh(tmp_path, capsys):
    import json

    import torch

    from repro import io, network
    from repro.cli import main

    box = _write_box(tmp_path / "box.obj")
    out = tmp_path / "scan.npz"
    assert main(["simulate", "--mesh", str(box), "--primitive", "hexahedron", "--copies", "2", "--seed", "4",
                 "--out", str(out)]) == 0
    scan = io.load_scan(out)
    assert [o["mesh"] for o in scan.meta["objects"]] == ["box", "box"]
    seen = set(np.unique(scan.labels["object_id"])) - {NONE}
    assert seen == {0, 1}                                   # both copies in view, labelled
    prims = set(np.unique(scan.labels["surface_primitive"][scan.labels["object_id"] >= 0])) - {NONE}
    assert prims == {int(SurfacePrimitive.RECTANGLE)}
    again = tmp_path / "again.npz"
    assert main(["simulate", "--mesh", str(box), "--primitive", "hexahedron", "--copies", "2", "--seed", "4",
                 "--out", str(again)]) == 0
    np.testing.assert_array_equal(io.load_scan(again).points, scan.points)   # same seed, same scan
    capsys.readouterr()

    torch.manual_seed(0)
    model = network.save(network.ShapeNets3D().eval(), tmp_path / "net.pt")
    assert main(["grasp", "--mesh", str(box), "--model", str(model), "--seed", "3"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["mesh"] == "box" and row["primitive"] == "any" and isinstance(row["success"], bool)
    assert main(["grasp", "--mesh", str(box), "--true-shape"]) == 2
    assert main(["simulate", "--mesh", str(_write_box(tmp_path / "mm.obj", scale=1000)), "--out", str(out)]) == 2
    assert "--scale 0.001" in capsys.readouterr().err


def test_new_meshes_load_and_keep_the_trial_seeds_of_the_first_five():
    from repro.everyday import COLLISION_FILE, GRASP_OBJECTS, mesh_file

    # a mesh trial's generator is seeded by the mesh's place in GRASP_OBJECTS: new ones go last
    assert list(GRASP_OBJECTS)[:5] == ["YcbCrackerBox", "YcbFoamBrick", "YcbPottedMeatCan", "YcbTomatoSoupCan",
                                       "YcbMustardBottle"]
    assert mesh_file("YcbChipsCan").name == COLLISION_FILE       # no visual mesh shipped: the hull stands in
    can = load_mesh("YcbChipsCan")
    assert can.primitive == YCB_OBJECTS["YcbChipsCan"]
    assert {1, 2} <= set(np.unique(can.surface).tolist())         # disks and a cylindrical side
    assert np.allclose(sorted(can.extents), [0.079, 0.079, 0.242], atol=0.003)
    for name in ("YcbBanana", "YcbPowerDrill", "YcbStrawberry"):
        m = load_mesh(name)
        assert m.primitive is None and len(m.triangles) > 100 and (m.surface == -1).all()


def test_read_mesh_triangulates_the_quads_open3ds_legacy_reader_skips(tmp_path):
    from repro.io import open3d, quiet_c_output, read_mesh

    f = tmp_path / "quad.obj"
    f.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\nf 1 2 5\n")
    with quiet_c_output():
        legacy = open3d().io.read_triangle_mesh(str(f))
    assert len(legacy.triangles) < 3                               # the quad is lost there
    v, t = read_mesh(f)
    assert v.shape[1] == 3 and len(t) == 3
    area = sum(np.linalg.norm(np.cross(v[b] - v[a], v[c] - v[a])) / 2 for a, b, c in t)
    assert area == pytest.approx(1.5)                              # the unit square and the side triangle
