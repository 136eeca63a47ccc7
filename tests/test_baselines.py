"""The RANSAC surface baseline and the Figure 7 protocol."""

import numpy as np
import pandas as pd
import pytest

from repro.baselines.ransac import classify_segment, outline_is_rectangle
from repro.approximation_experiment import success_table
from repro.primitives import SurfacePrimitive as SP


def patch(kind, rng, n=900, noise=0.001):
    if kind == "rectangle":
        p = np.c_[rng.uniform(-0.08, 0.08, n), rng.uniform(-0.05, 0.05, n), np.zeros(n)]
        nrm = np.tile([0, 0, -1.0], (n, 1))
    elif kind == "disk":
        r, a = 0.06 * np.sqrt(rng.random(n)), rng.uniform(0, 2 * np.pi, n)
        p = np.c_[r * np.cos(a), r * np.sin(a), np.zeros(n)]
        nrm = np.tile([0, 0, -1.0], (n, 1))
    elif kind == "cylinder":
        a = rng.uniform(-1.2, 1.2, n)
        p = np.c_[0.06 * np.sin(a), rng.uniform(-0.1, 0.1, n), -0.06 * np.cos(a)]
        nrm = np.c_[np.sin(a), np.zeros(n), -np.cos(a)]
    else:
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        u[:, 2] = -np.abs(u[:, 2])
        p, nrm = 0.07 * u, u
    return p + [0.1, 0.0, 1.0] + rng.normal(0, noise, (n, 3)), nrm


@pytest.mark.parametrize("kind, expect", [("rectangle", SP.RECTANGLE), ("disk", SP.DISK),
                                          ("cylinder", SP.CYLINDRICAL_SURFACE), ("sphere", SP.SPHERICAL_CAP)])
def test_ransac_names_clean_patches(kind, expect):
    rng = np.random.default_rng(3)
    p, n = patch(kind, rng)
    assert classify_segment(p, n, rng=np.random.default_rng(0)) == expect


def test_outline_rule():
    rng = np.random.default_rng(0)
    r, a = 0.05 * np.sqrt(rng.random(800)), rng.uniform(0, 2 * np.pi, 800)
    assert not outline_is_rectangle(np.c_[r * np.cos(a), r * np.sin(a)])
    assert outline_is_rectangle(rng.uniform(-0.05, 0.05, (800, 2)))


def test_success_table_columns():
    pred = pd.DataFrame({"truth": ["disk", "rectangle", "disk", "spherical cap"],
                         "proposed": ["disk", "rectangle", "rectangle", "spherical cap"],
                         "RANSAC": ["rectangle", "rectangle", "rectangle", "spherical cap"]})
    t = success_table(pred, ["proposed", "RANSAC"], {"proposed": 0.856, "RANSAC": 0.577})
    assert list(t.columns[:7]) == ["method", "n", "successes", "rate", "ci_low", "ci_high", "paper_rate"]
    assert t.successes.tolist() == [3, 2] and "proposed" in t.method[0]
    assert (t.ci_low <= t.rate).all() and (t.rate <= t.ci_high).all()
    assert t.rate_disk.tolist() == [0.5, 0.0] and t.rate_rectangle.tolist() == [1.0, 1.0]
    assert np.isnan(t.rate_cylindrical_surface).all()       # no such segment: no rate, not 0


def test_success_table_counts_no_answer_as_wrong_in_every_rate():
    pred = pd.DataFrame({"truth": ["disk", "disk", "rectangle"], "peer": ["disk", "", "rectangle"]})
    t = success_table(pred, ["peer"], {})
    assert t.rate[0] == pytest.approx(2 / 3) and t.rate_disk[0] == 0.5 and t.rate_rectangle[0] == 1.0


def test_curvature_proxies_on_exact_shapes():
    from repro.baselines.curvature import point_curvatures
    from repro.segmentation import grid_normals

    v, u = np.mgrid[0:80, 0:80]
    a = (u - 40) * 0.01                                  # cylinder of radius 0.1 m, axis along v
    cyl = np.stack([0.1 * np.sin(a), (v - 40) * 0.003, 1.0 - 0.1 * np.cos(a)], -1)
    mask = np.ones(u.shape, bool)
    kmax, kmin = point_curvatures(cyl, grid_normals(cyl, mask), mask)
    inner = np.s_[10:-10, 10:-10]
    assert np.nanmedian(kmax[inner]) == pytest.approx(10.0, rel=0.1)
    assert np.nanmedian(kmin[inner]) < 0.5
    flat = np.stack([(u - 40) * 0.003, (v - 40) * 0.003, np.ones(u.shape)], -1)
    kmax, kmin = point_curvatures(flat, grid_normals(flat, mask), mask)
    assert np.nanmax(kmax[inner]) < 1e-6


def test_end_to_end_object_grids_and_classify():
    import warnings

    from repro import network
    from repro.baselines import end_to_end
    from repro.eval.matching import majority_truth
    from repro.scene import SceneConfig, simulate
    from repro.segmentation import SegmentationWarning, segment
    from repro.voxel import VoxelConfig

    scan = simulate(5, SceneConfig(n_objects=3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan)
    labels, grids = end_to_end.object_grids(scan, seg, VoxelConfig())
    assert len(labels) == 3 and grids.shape == (3, 30, 30, 30)
    truth = majority_truth(scan.labels["object_primitive"], seg.object_label, labels)
    assert sorted(truth.tolist()) == [0, 1, 2]
    out = end_to_end.classify(network.ShapeNets3D(n_classes=3), scan, seg, VoxelConfig())
    assert set(out) == set(labels.tolist()) and set(out.values()) <= {0, 1, 2}


@pytest.mark.parametrize("kind, expect", [("rectangle", SP.RECTANGLE), ("disk", SP.DISK),
                                          ("cylinder", SP.CYLINDRICAL_SURFACE), ("sphere", SP.SPHERICAL_CAP)])
def test_cgal_efficient_ransac_names_clean_patches(kind, expect):
    from repro.baselines import efficient_ransac

    p, n = patch(kind, np.random.default_rng(3))
    assert efficient_ransac.classify_segment(p, n) == expect


def test_cgal_object_vote_and_empty_input():
    from repro.baselines import efficient_ransac
    from repro.primitives import ObjectPrimitive

    rng = np.random.default_rng(4)
    side, ns = patch("cylinder", rng)
    top, nt = patch("disk", rng, n=300)
    obj = efficient_ransac.classify_object(np.vstack([side, top]), np.vstack([ns, nt]))
    assert obj == ObjectPrimitive.CYLINDER
    assert efficient_ransac.classify_segment(np.zeros((0, 3)), np.zeros((0, 3))) is None
    nan = np.full((50, 3), np.nan)
    assert efficient_ransac.classify_object(nan, nan) is None


def test_ransac_answers_on_degenerate_segments():
    # a one-pixel rim: points on a line give no plane from three samples
    t = np.linspace(0, 0.1, 50)
    line = np.c_[t, 2 * t, np.full(50, 1.0)]
    normals = np.tile([0.0, 0.0, -1.0], (50, 1))
    assert classify_segment(line, normals) in set(SP)


def test_paired_comparison_counts_discordant_items():
    from repro.approximation_experiment import paired_comparison

    pred = pd.DataFrame({"truth": ["a"] * 10, "x": ["a"] * 9 + ["b"], "y": ["a"] * 5 + ["b"] * 5})
    r = paired_comparison(pred, "x", "y")
    assert (r["a_only"], r["b_only"], r["items"]) == (4, 0, 10)
    assert 0.1 < r["p_value"] < 0.2                  # exact: 2 / 2**4
    same = paired_comparison(pred, "x", "x")
    assert same["a_only"] == same["b_only"] == 0 and same["p_value"] == 1.0


def test_proposed_scores_refuse_a_grid_the_network_does_not_take():
    from repro.approximation_experiment import proposed_scores
    from repro.network import ShapeNets3D
    from repro.voxel import VoxelConfig

    with pytest.raises(ValueError, match="20\\^3 grids"):
        proposed_scores([], ShapeNets3D(n=20), vox_cfg=VoxelConfig(n=30))


def test_ransac_variants_are_extra_columns_on_the_same_segments():
    from repro.approximation_experiment import RANSAC_VARIANTS, surface_predictions
    from repro.network import ShapeNets3D
    from repro.scene import SceneConfig, simulate

    scans = [simulate(7, SceneConfig(n_objects=2))]
    base = surface_predictions(scans, ShapeNets3D(n=30).eval(), cgal=False, progress=False)
    pred = surface_predictions(scans, ShapeNets3D(n=30).eval(), cgal=False, progress=False,
                               ransac_variants=RANSAC_VARIANTS)
    assert list(pred.columns) == list(base.columns) + list(RANSAC_VARIANTS)
    assert len(pred) == len(base) > 0 and (pred.RANSAC == base.RANSAC).all()   # the baseline's draws are untouched
    for name in RANSAC_VARIANTS:
        assert pred[name].isin([s.label for s in SP]).all()


def test_plain_ransac_still_names_clean_patches():
    from repro.approximation_experiment import RANSAC_VARIANTS

    cfg = RANSAC_VARIANTS["RANSAC, inlier count alone"]
    p, n = patch("cylinder", np.random.default_rng(3))
    assert classify_segment(p, n, cfg, np.random.default_rng(0)) == SP.CYLINDRICAL_SURFACE


def test_curvature_features_cache_gives_the_computed_features(tmp_path, monkeypatch):
    from repro.baselines import curvature
    from repro.data.scans import load_or_simulate
    from repro.scene import SceneConfig

    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    scene = SceneConfig(n_objects=3)
    X1, y1 = curvature.training_features_cached([0, 1], scene=scene, progress=False)
    assert len(list((tmp_path / "datasets").glob("curvature-*.npz"))) == 1
    X2, y2 = curvature.training_features_cached([0, 1], scene=scene, progress=False)     # from the cache
    X0, y0 = curvature.training_features(load_or_simulate([0, 1], scene, progress=False))
    assert np.array_equal(X1, X2) and np.array_equal(y1, y2)
    assert np.array_equal(X0, X1) and np.array_equal(y0, y1) and len(y1) == 6


def test_surface_predictions_do_not_depend_on_the_number_of_workers():
    import torch

    from repro.approximation_experiment import surface_predictions
    from repro.network import ShapeNets3D
    from repro.scene import SceneConfig, simulate

    torch.manual_seed(0)
    net = ShapeNets3D(n=30).eval()
    scans = [simulate(s, SceneConfig(n_objects=2)) for s in (7, 8, 9)]
    # CGAL's shape detection draws from its own generator (repro.baselines.efficient_ransac), which
    # earlier calls in this process move on: only our seeded RANSAC is compared
    one = surface_predictions(scans, net, progress=False, workers=1, cgal=False)
    two = surface_predictions(scans, net, progress=False, workers=2, cgal=False)
    assert len(one) > 0 and set(one.scene) == {7, 8, 9}
    pd.testing.assert_frame_equal(one, two)


def _near_half(kind, rng, n=800):
    """Points of the half of a box, can or ball that faces a camera at the origin, 1 m away along +z."""
    if kind == "sphere":
        v = rng.normal(size=(n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        p = 0.05 * v[v[:, 2] < 0]
    elif kind == "cylinder":       # standing (axis along y, the image's up), seen from the side and a little above
        t, h = rng.uniform(0, 2 * np.pi, n), rng.uniform(-0.08, 0.08, n)
        side = np.stack([0.04 * np.cos(t), h, 0.04 * np.sin(t)], 1)
        lid = np.stack([0.04 * np.sqrt(rng.uniform(0, 1, n // 3)) * np.cos(t[:n // 3]), np.full(n // 3, -0.08),
                        0.04 * np.sqrt(rng.uniform(0, 1, n // 3)) * np.sin(t[:n // 3])], 1)
        p = np.vstack([side[side[:, 2] < 0], lid])
    else:                          # the front, top and one side face of a box
        u, w = rng.uniform(-1, 1, (n, 2)).T
        p = np.vstack([np.stack([0.06 * u, 0.04 * w, np.full(n, -0.03)], 1),
                       np.stack([0.06 * u, np.full(n, -0.04), 0.03 * w], 1),
                       np.stack([np.full(n, -0.06), 0.04 * u, 0.03 * w], 1)])
    return p + [0.0, 0.0, 1.0]


@pytest.mark.parametrize("kind", ["hexahedron", "cylinder", "sphere"])
def test_superquadric_exponents_name_the_primitive_of_a_single_view(kind):
    from repro.baselines import superquadric

    rng = np.random.default_rng(3)
    pts = _near_half(kind, rng) + rng.normal(0, 0.001, (1, 3))
    sq = superquadric.fit(pts)
    assert superquadric.classify(sq).label == kind
    assert sq.cost < 1e-3


def test_superquadric_gives_no_answer_for_too_few_points_and_learns_a_threshold():
    from repro.baselines import superquadric

    assert superquadric.fit(np.zeros((5, 3))) is None
    assert superquadric.name_of(None, 0.5) == ""
    exps = [(0.1, 0.12), (0.1, 0.15), (0.1, 0.8), (0.12, 0.9), (0.85, 0.95), None]
    truths = ["hexahedron", "hexahedron", "cylinder", "cylinder", "sphere", "sphere"]
    t = superquadric.choose_threshold(exps, truths)
    assert 0.15 < t < 0.8        # every threshold in between names the five fits right: the middle one
    assert [superquadric.name_of(e, t) for e in exps[:5]] == truths[:5]


def test_superquadric_fits_in_worker_processes_are_the_ones_made_here():
    from repro.baselines import superquadric
    from repro.scene import SceneConfig, simulate
    from repro.segmentation import segment

    scans = [simulate(s, SceneConfig(n_objects=4)) for s in (21, 22)]
    segs = [segment(s) for s in scans]
    pooled = superquadric.exponents_of_segmentations(scans, segs, workers=2)
    here = [superquadric.exponents_of_objects(s, g) for s, g in zip(scans, segs)]
    assert pooled == here and [len(d) for d in here] == [g.n_objects for g in segs]
