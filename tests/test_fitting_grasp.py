"""Primitive fitting on exact and noisy scans, and the grasp rules on canonical poses."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from repro.camera import KinectV2Noise
from repro.fitting import FitError, fit_primitive, median, percentiles, support_frame
from repro.fusion import integrate, object_primitive
from repro.grasp import GraspConfig, grasps
from repro.primitives import ObjectPrimitive as OP, SurfacePrimitive as SP
from repro.scene import SceneConfig, render_scan, single_object
from repro.segmentation import grid_normals

LYING = Rotation.from_euler("y", 90, degrees=True).as_matrix()
YAW = Rotation.from_euler("z", 30, degrees=True).as_matrix()
CASES = [
    ("flat box", OP.HEXAHEDRON, (0.22, 0.16, 0.06), YAW),
    ("tall box", OP.HEXAHEDRON, (0.12, 0.10, 0.17), YAW),
    ("standing cylinder", OP.CYLINDER, (0.12, 0.12, 0.15), None),
    ("lying cylinder", OP.CYLINDER, (0.12, 0.12, 0.22), YAW @ LYING),
    ("sphere", OP.SPHERE, (0.14, 0.14, 0.14), None),
]


def observe(prim, extents, R, noisy, seed=0):
    spec = single_object(prim, extents, R, eye=(0.5, -0.4, 0.8))
    cfg = SceneConfig(noise=KinectV2Noise(enabled=noisy))
    scan = render_scan(spec, cfg, np.random.default_rng(seed))
    m = scan.labels["object_id"] == 0
    # keep what the segmentation keeps: the object above the 8 mm support band
    plane = np.asarray(scan.meta["desk_plane"])
    h = scan.points.astype(float) @ plane[:3] + plane[3]
    m &= h > 0.008
    normals = grid_normals(scan.points.astype(float), m)
    return scan.points[m].astype(float), normals[m], plane, spec.objects[0]


def size_error(fit, spec):
    if spec.primitive == OP.HEXAHEDRON:
        # the boxes here only turn about the vertical: compare footprint edges (either order) and height
        got = sorted(fit.extents[:2]) + [fit.extents[2]]
        want = sorted(spec.extents[:2]) + [spec.extents[2]]
        return np.abs(np.subtract(got, want)).max()
    return np.abs(fit.extents - spec.extents).max()


@pytest.mark.parametrize("noisy, tol", [(False, 0.005), (True, 0.015)])
@pytest.mark.parametrize("name, prim, extents, R", CASES, ids=[c[0] for c in CASES])
def test_fitted_size_and_position(name, prim, extents, R, noisy, tol):
    pts, nrm, plane, spec = observe(prim, extents, R, noisy)
    fit = fit_primitive(prim, pts, plane, nrm)
    assert fit.primitive == prim
    assert size_error(fit, spec) < tol, (fit.extents, spec.extents)


def test_fitted_centres_match_truth():
    for name, prim, extents, R in CASES:
        spec = single_object(prim, extents, R, eye=(0.5, -0.4, 0.8))
        pts, nrm, plane, obj = observe(prim, extents, R, noisy=True)
        fit = fit_primitive(prim, pts, plane, nrm)
        T_cw = np.linalg.inv(spec.T_world_camera)
        true_c = T_cw[:3, :3] @ obj.T_world_object[:3, 3] + T_cw[:3, 3]
        assert np.linalg.norm(fit.center - true_c) < 0.015, name


def test_cylinder_pose_is_recognised():
    for R, pose in ((None, "standing"), (YAW @ LYING, "lying")):
        pts, nrm, plane, _ = observe(OP.CYLINDER, (0.12, 0.12, 0.2), R, noisy=True)
        fit = fit_primitive(OP.CYLINDER, pts, plane, nrm)
        assert fit.detail["pose"] == pose
        up = support_frame(plane)[2]
        cos = abs(fit.rotation[:, 2] @ up)
        assert (cos > 0.99) if pose == "standing" else (cos < 0.1)


def _best(prim, extents, R, max_opening=0.16):
    pts, nrm, plane, _ = observe(prim, extents, R, noisy=False)
    fit = fit_primitive(prim, pts, plane, nrm)
    return grasps(fit, plane, pts, GraspConfig(max_opening=max_opening)), support_frame(plane)[2], fit


def test_grasp_standing_cylinder_from_the_top():
    gs, up, fit = _best(OP.CYLINDER, (0.10, 0.10, 0.15), None)
    top = gs[0]
    assert top.surface == "top disk" and top.approach @ up < -0.99       # straight down
    assert abs(top.closing @ up) < 1e-6 and top.width == pytest.approx(0.10, abs=0.005)
    side = next(g for g in gs if g.surface == "side")
    assert abs(side.closing @ fit.rotation[:, 2]) < 1e-6                  # perpendicular to the axis
    assert "perpendicular to the axis" in side.rule


def test_grasp_lying_cylinder_closes_across_the_axis():
    gs, up, fit = _best(OP.CYLINDER, (0.10, 0.10, 0.22), YAW @ LYING)
    side = next(g for g in gs if g.surface == "side")
    assert abs(side.closing @ fit.rotation[:, 2]) < 1e-6
    assert side.width == pytest.approx(0.10, abs=0.006)
    ends = [g for g in gs if "end disk" in g.surface]
    assert ends and all("parallel to the desk" in g.rule and abs(g.closing @ up) < 1e-6 for g in ends)
    assert gs[0].surface == "side"                                         # from above ranks first


def test_lying_from_above_grasps_a_lying_cylinders_side_straight_down_and_nothing_else():
    pts, nrm, plane, _ = observe(OP.CYLINDER, (0.06, 0.06, 0.12), YAW @ LYING, noisy=False)
    fit = fit_primitive(OP.CYLINDER, pts, plane, nrm)
    up = support_frame(plane)[2]
    paper, ours = (next(g for g in grasps(fit, plane, pts, GraspConfig(lying_from_above=on)) if g.surface == "side")
                   for on in (False, True))
    assert paper.approach @ up > -0.99 and abs(paper.closing @ up) > 0.05  # the paper's: tilted towards the sensor
    assert ours.approach @ up < -0.99 and abs(ours.closing @ up) < 0.05    # ours: from above, closing level
    assert abs(ours.closing @ fit.rotation[:, 2]) < 1e-6 and ours.width == pytest.approx(paper.width, abs=1e-6)
    for prim, extents, R in ((OP.CYLINDER, (0.10, 0.10, 0.15), None), (OP.HEXAHEDRON, (0.12, 0.10, 0.17), YAW),
                             (OP.SPHERE, (0.08, 0.08, 0.08), None)):          # unchanged: standing, box, sphere
        pts, nrm, plane, _ = observe(prim, extents, R, noisy=False)
        fit = fit_primitive(prim, pts, plane, nrm)
        a, b = (grasps(fit, plane, pts, GraspConfig(lying_from_above=on)) for on in (False, True))
        assert [g.to_dict() for g in a] == [g.to_dict() for g in b]


def test_grasp_flat_box_top_closes_along_the_short_edge():
    gs, up, fit = _best(OP.HEXAHEDRON, (0.22, 0.12, 0.06), YAW)
    best = gs[0]
    assert best.approach @ up < -0.99 and "minimum opening" in best.rule
    assert best.width == pytest.approx(0.12, abs=0.005)
    sides = [g for g in gs if abs(g.approach @ up) < 0.1]
    assert len(sides) == 4 and all("parallel to the desk" in g.rule for g in sides)
    assert all(abs(g.closing @ up) < 1e-6 for g in sides)


def test_grasp_tall_box_side_faces_close_parallel_to_desk():
    gs, up, fit = _best(OP.HEXAHEDRON, (0.12, 0.09, 0.17), YAW)
    assert gs[0].approach @ up < -0.99 and gs[0].width == pytest.approx(0.09, abs=0.005)
    for g in gs[1:]:
        assert abs(g.closing @ up) < 1e-6


def test_grasp_sphere():
    gs, up, fit = _best(OP.SPHERE, (0.14,) * 3, None)
    assert len(gs) == 1 and gs[0].surface == "cap"
    assert gs[0].width == pytest.approx(0.14, abs=0.005)
    assert np.linalg.norm(gs[0].position - fit.center) == pytest.approx(0.07, abs=0.005)


def test_too_wide_is_flagged():
    gs, _, _ = _best(OP.HEXAHEDRON, (0.24, 0.20, 0.06), YAW, max_opening=0.08)
    assert not any(g.feasible for g in gs)
    gs, _, _ = _best(OP.HEXAHEDRON, (0.24, 0.07, 0.06), YAW, max_opening=0.08)
    assert gs[0].feasible and gs[0].width <= 0.08


def test_fit_bad_input():
    with pytest.raises(FitError, match="at least 10"):
        fit_primitive(OP.SPHERE, np.full((50, 3), np.nan), np.array([0, 0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="max_opening"):
        GraspConfig(max_opening=0)


def test_percentiles_and_median_are_numpys_bit_for_bit():
    # the fits call these instead of np.percentile / np.median for speed: the answers must not move
    rng = np.random.default_rng(0)
    for n in [1, 2, 3, 4, 5, 10, 11, 100, 101, 1499, 1500]:
        for x in (rng.normal(size=n), np.round(rng.normal(size=n), 1), 0.003 * rng.random(n) + 0.7):
            assert percentiles(x, (1, 99, 50, 25.0)) == [float(np.percentile(x, q)) for q in (1, 99, 50, 25.0)]
            assert median(x) == float(np.median(x))


def test_fusion_rules():
    L = np.array([[0.6, 0.4, 0, 0], [0.0, 0.1, 0.9, 0.0], [0.0, 0.2, 0.8, 0.0]])
    prim, surf, scores = object_primitive(L, np.array([100, 500, 400]))
    assert prim == OP.CYLINDER and surf == SP.CYLINDRICAL_SURFACE
    assert object_primitive(L, np.array([10000, 1, 1]))[0] == OP.HEXAHEDRON
    assert integrate(L, method="max").tolist() == [0.6, 0.4, 0.9, 0.0]
    with pytest.raises(ValueError, match="unknown integration"):
        integrate(L, method="vote")


def test_box_fallback_grasps_a_thin_box_whose_cylinder_is_too_wide():
    from repro.pipeline import _box_fallback

    pts, nrm, plane, _ = observe(OP.HEXAHEDRON, (0.22, 0.05, 0.12), YAW, noisy=False)
    cfg = GraspConfig()
    assert not cfg.box_fallback                      # the paper's method: off unless asked for
    cyl = fit_primitive(OP.CYLINDER, pts, plane, nrm)
    gs = grasps(cyl, plane, pts, cfg)
    assert not any(g.feasible for g in gs), [round(g.width, 3) for g in gs]   # nothing fits the hand
    box, boxed = _box_fallback(pts, nrm, plane, cfg, gs)
    assert box is not None and box.primitive == OP.HEXAHEDRON
    assert boxed[0].feasible and boxed[0].width < 0.08
    # where the box offers nothing inside the opening either, the grasps stay as they were
    none, same = _box_fallback(pts, nrm, plane, GraspConfig(max_opening=0.01), gs)
    assert none is None and same is gs


def _tee_points(n_step=0.005):
    """Top points of a T (a 4 cm grip under an 18 cm bar, 5 cm tall) on a desk at z = 0."""
    bar = np.mgrid[-0.09:0.09:n_step, 0.0:0.05:n_step].reshape(2, -1).T
    grip = np.mgrid[-0.02:0.02:n_step, -0.12:0.0:n_step].reshape(2, -1).T
    xy = np.vstack([bar, grip])
    return np.column_stack([xy, np.full(len(xy), 0.05)])


def test_slab_grasps_cross_the_grip_of_a_shape_too_wide_for_its_box():
    from repro.grasp import SLAB_RULE, slab_grasps

    pts = _tee_points()
    plane = np.array([0, 0, 1.0, 0.0])                    # desk z = 0, up +z
    gs = slab_grasps(pts, plane)
    assert 1 <= len(gs) <= 3 and all(g.rule == SLAB_RULE and g.feasible for g in gs)
    best = gs[0]
    assert best.width == pytest.approx(0.035, abs=1e-9)   # across the grip, not the 18 cm bar
    assert abs(best.closing[0]) == pytest.approx(1.0) and best.approach.tolist() == [0, 0, -1.0]
    assert -0.12 < best.position[1] < -0.015 and abs(best.position[0]) < 0.02   # on the grip
    assert best.position[2] == pytest.approx(0.05) and best.reach == pytest.approx(0.025)
    assert all(g.width <= GraspConfig().max_opening for g in gs)
    # the same shape in a camera frame (turned, desk elsewhere) gives the same grasp, turned
    R = Rotation.from_euler("xyz", [150, 10, 40], degrees=True).as_matrix()
    t = np.array([0.1, -0.2, 0.9])
    n = R @ plane[:3]
    moved = slab_grasps(pts @ R.T + t, np.r_[n, -(n @ t)])
    assert moved[0].width == pytest.approx(best.width, abs=1e-9)
    assert moved[0].position == pytest.approx(R @ best.position + t, abs=1e-9)
    assert abs(moved[0].closing @ (R @ best.closing)) == pytest.approx(1.0)
    # a plate wider than the hand every way has no slab to grip; too few points, none either
    plate = np.column_stack([np.mgrid[-0.1:0.1:0.005, -0.1:0.1:0.005].reshape(2, -1).T, np.full(1600, 0.02)])
    assert slab_grasps(plate, plane) == []
    assert slab_grasps(pts[:10], plane) == []
    assert best.to_dict()["reach"] == pytest.approx(0.025)


def test_points_fallback_appends_box_and_slab_grasps_after_the_rules():
    from repro.grasp import SLAB_RULE, fallback_grasps
    from repro.pipeline import _points_fallback

    pts, nrm, plane, _ = observe(OP.CYLINDER, (0.07, 0.07, 0.10), None, noisy=True)
    cfg = GraspConfig(points_fallback=True)
    assert GraspConfig().additions() == [] and cfg.additions() == ["grasps from the points"]
    cyl = fit_primitive(OP.CYLINDER, pts, plane, nrm)
    extra = _points_fallback(pts, nrm, plane, cfg)
    box = fit_primitive(OP.HEXAHEDRON, pts, plane, nrm)
    boxed = grasps(box, plane, pts, cfg)
    # first the box's grasps, each with its own reach, then the slabs
    assert [g.surface for g in extra[:len(boxed)]] == [g.surface for g in boxed]
    assert all(g.reach == pytest.approx(0.5 * float(np.abs(g.approach @ box.rotation) @ box.extents))
               for g in extra[:len(boxed)])
    assert [g.rule for g in extra[len(boxed):]] == [SLAB_RULE] * (len(extra) - len(boxed)) and len(extra) > len(boxed)
    assert [g.surface for g in _points_fallback(pts, nrm, plane, cfg, with_box=False)] == ["slab"] * (len(extra) - len(boxed))
    assert len(fallback_grasps(None, pts, plane, cfg)) == len(extra) - len(boxed)
    # the rule grasps themselves carry no reach (the trial takes half the fitted shape's extent)
    assert all(g.reach is None and "reach" not in g.to_dict() for g in grasps(cyl, plane, pts, cfg))


def test_mean_point_is_nanmean():
    from repro.grasp import _mean_point

    rng = np.random.default_rng(3)
    for n in (1, 7, 1500, 4099):
        p = rng.normal(size=(n, 3)) * 0.2 + [0, 0, 1]
        assert np.array_equal(_mean_point(p), np.nanmean(p, axis=0))
        p[0] = np.nan
        if n > 1:
            assert np.array_equal(_mean_point(p), np.nanmean(p, axis=0))
