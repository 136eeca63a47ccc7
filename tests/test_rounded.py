"""Rounded boxes and cylinders: the meshes, their labels, their scenes and their training segments."""

import numpy as np
import pytest

from repro.data.rounded import (RoundedConfig, rounded_box_mesh, rounded_cylinder_mesh, rounded_segments,
                                sample_rounded_box, sample_rounded_cylinder, simulate_rounded)
from repro.data.segments import DataConfig
from repro.everyday import triangle_normals
from repro.primitives import NONE, ObjectPrimitive, SurfacePrimitive
from repro.scene import SceneError


def test_a_rounded_box_lies_at_the_radius_from_its_inner_box_and_faces_outwards():
    e, r = np.array([0.12, 0.07, 0.09]), 0.012
    v, t = rounded_box_mesh(e, r)
    assert np.allclose(v.max(0) - v.min(0), e)
    inner = e / 2 - r
    dist = np.linalg.norm(np.maximum(np.abs(v) - inner, 0), axis=1)
    assert np.allclose(dist, r, atol=1e-12)             # every vertex on the rounded surface
    n, area = triangle_normals(v, t)
    assert (area > 0).all()
    assert (np.einsum("ij,ij->i", n, v[t].mean(1)) > 0).all()   # outwards
    a, b, c = e - 2 * r                                 # the inner box, grown by a ball of radius r
    assert np.isclose(area.sum(), 2 * (a * b + b * c + a * c) + 2 * np.pi * r * (a + b + c) + 4 * np.pi * r * r,
                      rtol=2e-3)


def test_a_rounded_cylinder_has_its_size_and_its_rims_rounded():
    v, t = rounded_cylinder_mesh(0.08, 0.15, 0.01)
    assert np.allclose(v.max(0) - v.min(0), [0.08, 0.08, 0.15], atol=1e-3)   # polygon: within a facet
    radial = np.hypot(v[:, 0], v[:, 1])
    rim = (radial > 0.03) & (np.abs(v[:, 2]) > 0.065)   # the rounded rims
    assert np.allclose(np.hypot(radial[rim] - 0.03, np.abs(v[rim, 2]) - 0.065), 0.01, atol=1e-12)
    n, _ = triangle_normals(v, t)
    assert (np.einsum("ij,ij->i", n, v[t].mean(1)) > 0).all()


@pytest.mark.parametrize("call, message", [
    (lambda: rounded_box_mesh([0.1, 0.02, 0.1], 0.01), "radius must lie in"),
    (lambda: rounded_box_mesh([0.1, -0.02, 0.1], 0.005), "three positive lengths"),
    (lambda: rounded_cylinder_mesh(0.05, 0.1, 0.03), "radius must lie in"),
    (lambda: RoundedConfig(size_min=(0.3, 0.1, 0.1)), "size_min <= size_max"),
    (lambda: RoundedConfig(cylinder_share=1.5), "probability"),
    (lambda: RoundedConfig(radius=(0.01, 0.005)), "radius"),
])
def test_bad_settings_say_what_is_wrong(call, message):
    with pytest.raises(SceneError, match=message):
        call()


def test_sampled_shapes_are_labelled_as_chapter_8_labels_the_ycb_meshes():
    rng = np.random.default_rng(3)
    box, can = sample_rounded_box(rng), sample_rounded_cylinder(rng)
    assert box.primitive == ObjectPrimitive.HEXAHEDRON and can.primitive == ObjectPrimitive.CYLINDER
    assert set(np.unique(box.surface)) == {NONE, SurfacePrimitive.RECTANGLE}      # faces, and the bands between
    assert set(np.unique(can.surface)) == {NONE, SurfacePrimitive.DISK, SurfacePrimitive.CYLINDRICAL_SURFACE}
    lo, hi = np.asarray(RoundedConfig().size_min), np.asarray(RoundedConfig().size_max)
    assert (box.extents >= lo.min() - 1e-9).all() and (box.extents <= hi.max() + 1e-9).all()


def test_scenes_come_from_their_seed_and_label_their_pixels():
    cfg = RoundedConfig(n_objects=3)
    a, b = simulate_rounded(5, cfg), simulate_rounded(5, cfg)
    assert np.array_equal(a.points, b.points, equal_nan=True)
    assert not np.array_equal(a.points, simulate_rounded(6, cfg).points, equal_nan=True)
    ids = np.unique(a.labels["object_id"])
    assert set(ids) == {NONE, 0, 1, 2}
    on_objects = a.labels["object_id"] >= 0
    assert (a.labels["surface_primitive"][on_objects] >= 0).mean() > 0.7        # the rounded bands are thin
    with pytest.raises(SceneError, match="non-negative integer"):
        simulate_rounded(-1)


def test_training_segments_carry_surface_labels(tmp_path, monkeypatch):
    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    grids, labels, table = rounded_segments(RoundedConfig(n_scenes=1, n_objects=3), DataConfig(), progress=False)
    assert len(grids) == len(labels) == len(table) > 0
    assert grids.shape[1:] == (30, 30, 30) and set(labels) <= {0, 1, 2}
    again = rounded_segments(RoundedConfig(n_scenes=1, n_objects=3), DataConfig(), progress=False)
    assert np.array_equal(again[0], grids)                                         # from the cache
