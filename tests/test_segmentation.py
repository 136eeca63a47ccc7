"""Support removal, object split and the two-step region growing."""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from repro.eval import segmentation as ev
from repro import io, paths
from repro.camera import KinectV2Noise
from repro.cli import main
from repro.primitives import ObjectPrimitive as OP
from repro.scene import SceneConfig, render_scan, simulate, single_object
from repro.segmentation import (
    SegmentationConfig,
    SegmentationError,
    SegmentationWarning,
    grid_edges,
    grid_normals,
    lone_neighbours,
    ransac_plane,
    refine_plane,
    unique_pairs,
    segment,
)

EXACT = SceneConfig(noise=KinectV2Noise(enabled=False))
NOISY = SceneConfig()


def one_object(prim, extents, R=None, noisy=False, seed=0):
    spec = single_object(prim, extents, R)
    cfg = NOISY if noisy else EXACT
    return render_scan(spec, cfg, np.random.default_rng(seed))


def pieces(scan, labels, min_share=0.05):
    """For each true surface: the segments holding at least ``min_share`` of it."""
    sid = scan.labels["surface_id"]
    out = {}
    for s in np.unique(sid[sid >= 0]):
        m = sid == s
        segs, counts = np.unique(labels[m], return_counts=True)
        out[int(s)] = {int(g) for g, c in zip(segs, counts) if g >= 0 and c >= min_share * m.sum()}
    return out


@pytest.mark.parametrize("noisy", [False, True])
def test_box_faces_give_one_segment_each(noisy):
    R = Rotation.from_euler("z", 20, degrees=True).as_matrix()
    scan = one_object(OP.HEXAHEDRON, (0.18, 0.14, 0.12), R, noisy=noisy)
    seg = segment(scan)
    assert seg.n_objects == 1
    p = pieces(scan, seg.segment_label)
    assert len(p) == 3                                  # three faces in view
    assert all(len(v) == 1 for v in p.values())         # each one segment
    assert len(set().union(*p.values())) == 3           # and three different segments
    surf = ev.score_surfaces(scan.labels["surface_id"], scan.labels["object_id"], seg.segment_label)
    assert surf.found.all()


@pytest.mark.parametrize("noisy", [False, True])
def test_cylinder_side_split_by_step1_and_merged_by_step2(noisy):
    R = Rotation.from_euler("y", 90, degrees=True).as_matrix()     # lying: a wide curved side
    scan = one_object(OP.CYLINDER, (0.16, 0.16, 0.22), R, noisy=noisy)
    seg = segment(scan)
    side = 0                                            # face 0 of object 0
    m = scan.labels["surface_id"] == side
    s1, c1 = np.unique(seg.step1_label[m], return_counts=True)
    assert (c1 >= 0.05 * m.sum()).sum() >= 2            # step 1: several segments on the side
    s2, c2 = np.unique(seg.segment_label[m], return_counts=True)
    assert c2.max() >= 0.9 * m.sum()                    # step 2: one segment holds it


def test_standing_cylinder_top_and_side_stay_apart():
    scan = one_object(OP.CYLINDER, (0.14, 0.14, 0.15))
    seg = segment(scan)
    p = pieces(scan, seg.segment_label)
    assert len(p[0]) == 1 and len(p[1]) == 1 and p[0] != p[1]


@pytest.mark.parametrize("noisy", [False, True])
def test_sphere_is_one_segment(noisy):
    scan = one_object(OP.SPHERE, (0.16,) * 3, noisy=noisy)
    seg = segment(scan)
    m = scan.labels["object_id"] == 0
    segs, counts = np.unique(seg.segment_label[m], return_counts=True)
    assert counts.max() >= 0.9 * m.sum()


@pytest.fixture(scope="module")
def scene_and_seg():
    scan = simulate(21, NOISY)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        return scan, segment(scan)


def test_segments_never_cross_objects(scene_and_seg):
    _, seg = scene_and_seg
    s, o = seg.segment_label.ravel(), seg.object_label.ravel()
    m = s >= 0
    pairs = np.unique(np.stack([s[m], o[m]]), axis=1)
    assert len(np.unique(pairs[0])) == pairs.shape[1]   # each segment in exactly one object
    assert ((s >= 0) == (o >= 0)).all()


def test_objects_separated_and_support_found(scene_and_seg):
    scan, seg = scene_and_seg
    objs = ev.score_objects(scan.labels["object_id"], seg.object_label)
    assert objs.separated.all() and seg.n_objects == 10
    desk = (scan.labels["object_id"] < 0) & scan.valid
    assert seg.support[desk].mean() > 0.98
    n = np.asarray(scan.meta["desk_plane"][:3])
    assert abs(np.dot(seg.plane[:3], n)) > 0.999       # the desk's normal, up to noise


def test_grid_normals_of_a_plane():
    v, u = np.mgrid[0:40, 0:50]
    pts = np.stack([(u - 25) * 0.003, (v - 20) * 0.003, np.full(u.shape, 1.0) + 0.2 * (u - 25) * 0.003], -1)
    n = grid_normals(pts, np.ones(u.shape, bool))
    expect = np.array([0.2, 0, -1.0]) / np.linalg.norm([0.2, 0, -1.0])   # z = 1 + 0.2 x, towards the camera
    np.testing.assert_allclose(n.reshape(-1, 3), np.broadcast_to(expect, (2000, 3)), atol=1e-5)


def test_unorganized_cloud_segments_too():
    scan = simulate(2, SceneConfig(n_objects=3, noise=KinectV2Noise(enabled=False)))
    pts = scan.points.reshape(-1, 3)
    keep = np.all(np.isfinite(pts), axis=1)
    flat = io.Scan(points=pts[keep][::2])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(flat)
    assert seg.segment_label.shape == (len(flat.points),)
    assert seg.n_objects == 3


def test_empty_and_all_nan_scans():
    with pytest.raises(SegmentationError, match="no valid"):
        segment(io.Scan(points=np.full((10, 12, 3), np.nan)))
    with pytest.raises(SegmentationError, match="no valid"):
        segment(io.Scan(points=np.zeros((0, 3))))


def test_no_support_plane():
    pts = np.random.default_rng(0).uniform(-0.5, 0.5, (20000, 3)) + [0, 0, 1.5]
    with pytest.raises(SegmentationError, match="no support plane"):
        segment(io.Scan(points=pts))


def test_object_under_minimum_points_is_dropped_with_warning():
    v, u = np.mgrid[0:100, 0:120]
    pts = np.stack([(u - 60) * 0.004, (v - 50) * 0.004, np.ones(u.shape)], -1)
    pts[40:45, 50:56, 2] = 0.95                    # a 30-point blob 5 cm in front of the plane
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        seg = segment(io.Scan(points=pts))
    messages = [str(w.message) for w in caught if w.category is SegmentationWarning]
    assert any("dropped 1 cluster(s) under 100 points (30 points)" in m for m in messages)
    assert any("no object above the support plane" in m for m in messages)
    assert seg.n_objects == 0 and (seg.segment_label == -1).all() and seg.warnings == messages


def test_bad_thresholds():
    with pytest.raises(ValueError, match="t_n is an angle"):
        SegmentationConfig(t_n=0)
    with pytest.raises(ValueError, match="merge_ratio"):
        SegmentationConfig(merge_ratio=1.5)


@pytest.mark.parametrize("name, min_objects", [("milk_cartoon_all_small_clorox.pcd", 3),
                                               ("table_scene_mug_stereo_textured.pcd", 1)])
def test_real_scans(name, min_objects):
    scan = io.load_scan(paths.data_dir() / "real" / name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan)
    assert seg.segment_label.shape == (480, 640)
    sizes = np.bincount(seg.object_label[seg.object_label >= 0])
    assert (sizes > 3000).sum() >= min_objects
    assert seg.support.mean() > 0.2


def test_cli_segment(tmp_path, capsys):
    scan_file = tmp_path / "s.npz"
    assert main(["simulate", "--seed", "4", "--objects", "3", "--out", str(scan_file)]) == 0
    out = tmp_path / "seg.npz"
    assert main(["segment", str(scan_file), "--out", str(out)]) == 0
    with np.load(out) as z:
        assert z["object_label"].shape == (424, 512) and z["object_label"].dtype == np.int32
        assert z["segment_label"].shape == (424, 512) and z["segment_label"].dtype == np.int32
        assert z["object_label"].max() == 2
    bad = tmp_path / "bad.npz"
    np.savez(bad, points=np.full((4, 4, 3), np.nan, np.float32))
    assert main(["segment", str(bad), "--out", str(tmp_path / "x.npz")]) == 2
    assert "no valid" in capsys.readouterr().err


def test_scoring_on_perfect_and_merged_labels(scene_and_seg):
    scan, _ = scene_and_seg
    sid, oid = scan.labels["surface_id"], scan.labels["object_id"]
    perfect = ev.score_surfaces(sid, oid, sid)
    assert perfect.found.all() and not perfect.over.any() and not perfect.under.any()
    merged = ev.score_surfaces(sid, oid, oid)         # every object one segment
    multi = merged.groupby("object_id").size() > 1
    assert merged[merged.object_id.isin(multi[multi].index)].under.any()


def test_interior_pixels_tell_slivers_from_faces():
    sid = np.full((12, 12), -1)
    sid[1:6, 1:6] = 3                     # a 5 x 5 face: its inner 3 x 3 is interior
    sid[8, 1:11] = 4                      # a one-pixel sliver: no interior
    assert ev.interior_pixels(sid) == {3: 9}
    s = ev.score_surfaces(sid, np.where(sid >= 0, 0, -1), sid, min_pixels=5)
    assert dict(zip(s.surface_id, s.interior)) == {3: 9, 4: 0}
    assert ev.interior_pixels(sid.ravel()) is None


def test_refined_plane_forgets_small_differences():
    # Two planes that differ in the last digits refit to the very same plane.
    rng = np.random.default_rng(3)
    xy = rng.uniform(-0.5, 0.5, (5000, 2))
    pts = np.c_[xy, 1.0 + 0.002 * rng.standard_normal(5000)]
    pts = np.r_[pts, rng.uniform(-0.5, 0.5, (500, 3)) + [0, 0, 0.7]]   # clutter off the plane
    a = np.array([0.0, 0.0, -1.0, 1.0])
    b = np.array([1e-4, -2e-4, -1.0, 1.0003])
    b /= np.linalg.norm(b[:3])
    ra, rb = refine_plane(pts, a, 0.008), refine_plane(pts, b, 0.008)
    assert np.array_equal(ra, rb)
    assert abs(ra[2]) > 0.9999 and abs(abs(ra[3]) - 1.0) < 1e-3


def test_ransac_plane_finds_the_plane_and_depends_on_the_generator_only():
    rng = np.random.default_rng(4)
    plane = np.c_[rng.uniform(-0.5, 0.5, (3000, 2)), 1.0 + 0.002 * rng.standard_normal(3000)]
    clutter = rng.uniform(-0.5, 0.5, (2000, 3)) + [0, 0, 0.6]
    pts = np.r_[clutter, plane]
    m1, n1 = ransac_plane(pts, 0.008, 200, np.random.default_rng(7))
    m2, n2 = ransac_plane(pts, 0.008, 200, np.random.default_rng(7))
    assert np.array_equal(m1, m2) and n1 == n2
    assert abs(m1[2]) > 0.99 and abs(abs(m1[3]) - 1.0) < 0.01
    assert 2900 <= n1 <= 3100              # the plane's points, few of the clutter's
    # Only degenerate triples (all points equal): no plane, and segment says so.
    model, n = ransac_plane(np.ones((50, 3)), 0.008, 10, np.random.default_rng(0))
    assert n == 0 and not model.any()
    with pytest.raises(SegmentationError, match="no support plane"):
        segment(io.Scan(points=np.ones((50, 3))))


def test_support_plane_is_the_same_in_every_call():
    # Open3D's threaded segment_plane gave this training scan two different planes in
    # six calls; the seeded RANSAC must give one.
    scan = simulate(27, NOISY)
    planes = {segment(scan).plane.tobytes() for _ in range(6)}
    assert len(planes) == 1


def test_unique_pairs_and_lone_knn_bounds():
    assert unique_pairs(np.array([3, 1, 1]), np.array([1, 3, 1])).tolist() == [[1, 3]]
    for bad in (-1, 1, 2):
        with pytest.raises(ValueError, match="lone_knn"):
            SegmentationConfig(lone_knn=bad)
    SegmentationConfig(lone_knn=0)
    SegmentationConfig(lone_knn=3)



def test_unique_pairs_sorts_as_numpy_unique_of_rows():
    rng = np.random.default_rng(3)
    i, j = rng.integers(0, 50, 400), rng.integers(0, 50, 400)
    e = np.sort(np.stack([i, j], axis=1), axis=1)
    want = np.unique(e[e[:, 0] != e[:, 1]], axis=0)
    got = unique_pairs(i, j)
    assert got.dtype == want.dtype and np.array_equal(got, want)
    assert unique_pairs(np.array([2, 2]), np.array([2, 2])).shape == (0, 2)


def _tree_neighbours(points, cand, lone, k):
    from scipy.spatial import cKDTree

    ci = np.flatnonzero(cand)
    _, nb = cKDTree(points[ci]).query(points[lone], k=k + 1)
    return ci[nb[:, 1:]]


def test_grid_neighbours_are_the_k_d_trees_or_refused():
    """The grid search behind lone_neighbours gives scipy's cKDTree answer, order included,
    or none: on a noisy cloud (no equal distances) always the tree's; on a quantized one
    (many equal distances, as in real depth) the tree's set with a normal equal to the
    last bit, and on duplicated points none (which copy is "the point itself" is the tree's
    choice)."""
    from repro.segmentation import _lone_normals, _tree_order_knn

    rng = np.random.default_rng(5)
    k = 8
    noisy = np.c_[rng.uniform(-0.3, 0.3, (4000, 2)), 1 + 0.01 * rng.standard_normal(4000)]
    noisy = np.r_[noisy, [[2.0, 2.0, 3.0]]]                       # an outlier far from the rest
    cand = np.ones(len(noisy), bool)
    lone = np.r_[rng.choice(4000, 200, replace=False), 4000]
    got = _tree_order_knn(noisy, np.flatnonzero(cand), lone, k)
    assert got is not None and np.array_equal(got, _tree_neighbours(noisy, cand, lone, k))
    # Real, quantized depth (mOSD learn frames): equal distances inside the k nearest
    # (learn1), and at the k-th (learn7, refused).
    from repro.data import mosd
    import repro.segmentation as seg_module

    for name, accepted in (("learn1", True), ("learn7", False)):
        seen = {}
        real = seg_module.lone_neighbours

        def spy(points, cand, ok, k=8):
            seen.update(points=np.ascontiguousarray(points), cand=cand, ok=ok)
            return real(points, cand, ok, k)

        seg_module.lone_neighbours = spy
        try:
            segment(mosd.load(name))
        finally:
            seg_module.lone_neighbours = real
        pts, ci = seen["points"], np.flatnonzero(seen["cand"])
        lone_r = np.flatnonzero(seen["cand"] & ~seen["ok"])
        status = seg_module._grid_knn(pts, ci, lone_r, k + 2)[2]
        got = _tree_order_knn(pts, ci, lone_r, k)
        assert (got is not None) == accepted and (status > 0).any()
        if accepted:
            tree = _tree_neighbours(pts, seen["cand"], lone_r, k)
            assert np.array_equal(np.sort(got, 1), np.sort(tree, 1))
            assert np.array_equal(_lone_normals(pts, lone_r, got), _lone_normals(pts, lone_r, tree))
    # Duplicated points: refused.
    dup = np.r_[noisy, noisy[:10]]
    assert _tree_order_knn(dup, np.arange(len(dup)), np.arange(5), k) is None
    # lone_neighbours gives the same normals and edges either way.
    cand = np.ones(len(noisy), bool)
    ok = np.ones(len(noisy), bool)
    ok[lone[:50] % len(noisy)] = False
    lone_i, normals, edges = lone_neighbours(noisy, cand, ok, k)
    nb = _tree_neighbours(noisy, cand, lone_i, k)
    assert np.array_equal(normals, _lone_normals(noisy, lone_i, nb))
    assert np.array_equal(edges, unique_pairs(np.repeat(lone_i, k), nb.ravel()))


def test_radix_argsort_and_edge_mask_match_numpy():
    from repro.segmentation import _within_one, stable_argsort

    rng = np.random.default_rng(11)
    x = np.round(rng.normal(0, 1, 5000), 2)                # many equal values
    x[::17], x[::19], x[::23] = 0.0, -0.0, np.nan
    x[::29] = np.inf
    x[::31] = -np.inf
    assert np.array_equal(stable_argsort(x), np.argsort(x, kind="stable"))
    assert stable_argsort(np.zeros(0)).shape == (0,)
    labels = rng.integers(-1, 4, 300)
    edges = rng.integers(0, 300, (2000, 2))
    want = (labels[edges[:, 0]] >= 0) & (labels[edges[:, 0]] == labels[edges[:, 1]])
    assert np.array_equal(_within_one(edges, labels), want)

def test_compiled_graph_steps_match_their_definitions():
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from repro.segmentation import _clusters, _csr_smoothness, grid_edges

    rng = np.random.default_rng(5)
    mask = rng.random((20, 30)) < 0.6
    pts = rng.random((20, 30, 3))
    edges, length = grid_edges(mask, pts)
    v, u = np.divmod(edges, 30)
    assert mask.ravel()[edges].all() and (np.abs(v[:, 0] - v[:, 1]) <= 1).all() and (np.abs(u[:, 0] - u[:, 1]) <= 1).all()
    assert np.allclose(length, np.linalg.norm(pts.reshape(-1, 3)[edges[:, 0]] - pts.reshape(-1, 3)[edges[:, 1]], axis=1))
    assert len(np.unique(np.sort(edges, axis=1), axis=0)) == len(edges)       # each pair once
    # clusters: the components of the graph, small ones dropped, numbered by first pixel
    close = edges[length < 0.5]
    comp, dropped, dropped_points = _clusters(600, close, 4)
    n = 600
    ref = connected_components(coo_matrix((np.ones(len(close)), (close[:, 0], close[:, 1])), shape=(n, n)),
                               directed=False)[1]
    touched = np.zeros(n, bool)
    touched[close.ravel()] = True
    sizes = np.bincount(ref[touched], minlength=ref.max() + 1)
    kept = touched & (sizes[ref] >= 4)
    assert ((comp >= 0) == kept).all()
    assert dropped == int(((sizes > 0) & (sizes < 4)).sum()) and dropped_points == int(sizes[(sizes > 0) & (sizes < 4)].sum())
    _, dropped3, points3 = _clusters(600, close, 4, 3)          # components under 3 nodes go uncounted
    assert dropped3 == int(((sizes >= 3) & (sizes < 4)).sum()) and points3 == int(sizes[(sizes >= 3) & (sizes < 4)].sum())
    pairs = np.unique(np.c_[comp[kept], ref[kept]], axis=0)
    assert len(pairs) == len(np.unique(comp[kept])) == len(np.unique(ref[kept]))   # same partition
    first = [np.flatnonzero(comp == c)[0] for c in range(comp.max() + 1)]
    assert first == sorted(first)
    # adjacency: every edge both ways; smoothness 0 where all neighbours share a normal
    nrm = np.tile([0.0, 0.0, 1.0], (n, 1))
    indptr, indices, smooth = _csr_smoothness(n, edges, nrm)
    assert indptr[-1] == 2 * len(edges)
    assert sorted(indices[indptr[edges[0, 0]]:indptr[edges[0, 0] + 1]]).count(edges[0, 1]) == 1
    deg = np.bincount(edges.ravel(), minlength=n)
    assert np.allclose(smooth[deg > 0], 0) and np.all(smooth[deg == 0] == 2)



def _absorb_by_definition(labels, edges, min_points, rounds):
    """absorb_fragments as first written, in whole-array numpy steps (the compiled one must agree)."""
    from repro.segmentation import dense_ranks

    labels = labels.copy()
    size = np.bincount(labels[labels >= 0])
    free = (labels >= 0) & (size[np.maximum(labels, 0)] < min_points)
    for _ in range(rounds):
        moved = False
        for x, y in ((edges[:, 0], edges[:, 1]), (edges[:, 1], edges[:, 0])):
            take = free[x] & ~free[y] & (labels[y] >= 0)
            labels[x[take]] = labels[y[take]]          # several takers: the last edge's label
            free[x[take]] = False
            moved |= bool(take.any())
        if not moved:
            break
    labels[labels >= 0] = dense_ranks(labels[labels >= 0])
    return labels


def test_absorb_fragments_matches_its_definition():
    from repro.segmentation import absorb_fragments

    rng = np.random.default_rng(8)
    for _ in range(200):
        n = int(rng.integers(5, 300))
        labels = rng.integers(-1, int(rng.integers(1, 30)), n)
        edges = rng.integers(0, n, (int(rng.integers(0, 3 * n)), 2))
        min_points, rounds = int(rng.integers(1, 30)), int(rng.integers(1, 12))
        assert np.array_equal(absorb_fragments(labels, edges, min_points, rounds),
                              _absorb_by_definition(labels, edges, min_points, rounds))

def test_grid_edges_reject_wrong_shapes():
    with pytest.raises(ValueError, match="H x W"):
        grid_edges(np.ones(10, bool))
    with pytest.raises(ValueError, match="do not match"):
        grid_edges(np.ones((4, 4), bool), np.zeros((4, 5, 3)))


def test_lone_pixels_get_normals_from_their_3d_neighbours():
    v, u = np.mgrid[0:40, 0:50]
    pts = np.stack([(u - 25) * 0.003, (v - 20) * 0.003, 1.0 + 0.2 * (u - 25) * 0.003], -1)
    mask = (u % 2 == 0) & (v % 2 == 0)          # no pixel has a valid row or column neighbour
    grid = grid_normals(pts, mask)
    assert np.isnan(grid[mask]).all()
    ok = np.zeros(mask.size, bool)
    lone, n, edges = lone_neighbours(pts.reshape(-1, 3), mask.ravel(), ok, k=8)
    np.testing.assert_array_equal(lone, np.flatnonzero(mask))
    expect = np.array([0.2, 0, -1.0]) / np.linalg.norm([0.2, 0, -1.0])
    np.testing.assert_allclose(n, np.broadcast_to(expect, n.shape), atol=1e-6)
    assert (edges[:, 0] < edges[:, 1]).all() and len(np.unique(edges, axis=0)) == len(edges)
    assert np.isin(edges, lone).all()
    # nothing to do when every candidate has a grid normal
    lone, n, edges = lone_neighbours(pts.reshape(-1, 3), mask.ravel(), mask.ravel(), k=8)
    assert len(lone) == len(n) == len(edges) == 0


def test_lone_pixels_join_their_objects():
    scan = simulate(5, SceneConfig())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        off = segment(scan, SegmentationConfig(lone_knn=0))
        on = segment(scan)
    obj = scan.labels["object_id"] >= 0
    assert (on.object_label[obj] >= 0).mean() > (off.object_label[obj] >= 0).mean()
    # the extra links stay inside true objects: each segment's pixels belong to its majority object
    lab, truth = on.segment_label.ravel(), scan.labels["object_id"].ravel()
    m = (lab >= 0) & (truth >= 0)
    pairs, counts = np.unique(np.stack([lab[m], truth[m]]), axis=1, return_counts=True)
    majority = np.zeros(lab.max() + 1)
    np.maximum.at(majority, pairs[0], counts)
    assert majority.sum() / m.sum() > 0.995


def test_reused_segmentations_give_the_fresh_result_once_per_scan_and_configuration():
    import dataclasses

    from repro.scene import SceneConfig, simulate
    from repro.segmentation import SegmentationConfig, reused_segmentations, segment

    scan = simulate(5, SceneConfig(n_objects=3))
    fresh = segment(scan)
    other = SegmentationConfig(object_split="convexity")
    with reused_segmentations():
        a, b, c = segment(scan), segment(scan), segment(scan, other)
        again = segment(dataclasses.replace(scan, points=scan.points.copy()))   # another array: computed anew
    assert a is b and a is not c and again is not a
    for name in ("object_label", "segment_label", "step1_label", "support"):
        np.testing.assert_array_equal(getattr(a, name), getattr(fresh, name))
    assert not a.segment_label.flags.writeable           # shared, so nobody may change it
    assert segment(scan) is not a and segment(scan).segment_label.flags.writeable   # outside: fresh again


def test_grid_normals_read_non_finite_mask_points_as_nan_to_num_does():
    from repro.segmentation import _grid_normals, grid_normals

    rng = np.random.default_rng(2)
    v, u = np.mgrid[:40, :50]
    p = np.stack([0.002 * u, 0.002 * v, 1.0 + 0.001 * u + 0.0005 * rng.random(u.shape)], axis=-1)
    p[3, 4] = np.nan
    p[10, 10, 2] = np.inf
    p[20, 30, 0] = -np.inf
    mask = rng.random(u.shape) < 0.8
    mask[3, 4] = mask[10, 10] = mask[20, 30] = True
    got = grid_normals(p, mask)
    assert np.array_equal(got, _grid_normals(np.nan_to_num(p), mask, 1), equal_nan=True)
    assert np.isfinite(got[mask]).all(axis=1).mean() > 0.8
