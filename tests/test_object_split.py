"""The object split against labelled objects, and the split that survives contact."""

import warnings

import numpy as np
import pytest

from repro.eval.objects import score_split, split_table
from repro.primitives import ObjectPrimitive
from repro.scene import ObjectSpec, SceneConfig, SceneSpec, look_at, render_scan
from repro.segmentation import SegmentationConfig, SegmentationWarning, segment


def test_split_scores_whole_over_and_under():
    t = np.array([0] * 10 + [1] * 10 + [-1] * 5)
    whole = score_split(t, np.array([3] * 10 + [4] * 10 + [-1] * 5), min_points=1)
    assert whole.found.all() and not whole.over.any() and not whole.under.any()
    assert whole.iou.tolist() == [1.0, 1.0]
    merged = score_split(t, np.array([3] * 20 + [-1] * 5), min_points=1)
    assert merged.under.all() and not merged.found.any()
    split = score_split(t, np.array([3] * 5 + [5] * 5 + [4] * 10 + [-1] * 5), min_points=1)
    assert split.over.tolist() == [True, False] and split.found.tolist() == [False, True]
    lost = score_split(t, np.array([-1] * 10 + [4] * 10 + [-1] * 5), min_points=1)
    assert lost.coverage.tolist() == [0.0, 1.0] and not lost.found[0]


def test_parts_of_one_object_are_not_foreign_to_each_other():
    t = np.array([41] * 10 + [42] * 10 + [50] * 10)        # mOSD: object 4 in two parts, object 5
    e = np.array([1] * 20 + [2] * 10)                       # the two parts in one estimate
    plain = score_split(t, e, min_points=1)
    owned = score_split(t, e, min_points=1, owner=lambda x: x // 10)
    assert plain.under[:2].all() and owned.found[:2].all() and owned.found.all()


def test_split_table_has_a_row_per_group_and_overall():
    import pandas as pd

    rows = pd.DataFrame({"points": [100, 300], "iou": [1.0, 0.5], "found": [True, False], "over": [False, True],
                         "under": [False, False], "group": ["a", "b"]})
    t = split_table(rows)
    assert t.group.tolist() == ["a", "b", "all"]
    assert t.weighted_overlap.iloc[-1] == pytest.approx((100 * 1.0 + 300 * 0.5) / 400)


def _stack(on_top: bool):
    """Two boxes, touching: side by side, or one lying on the other (no gap for Euclidean clustering).

    Side by side, the second box is set back by 3 cm: faces that continue each other in
    one plane (two boxes exactly flush) cannot be told apart by their geometry.
    """
    a = np.eye(4)
    a[:3, 3] = [0.0, 0.0, 0.05]
    b = np.eye(4)
    b[:3, 3] = [0.0, 0.0, 0.10 + 0.03] if on_top else [-0.03, 0.16, 0.05]
    boxes = (ObjectSpec(ObjectPrimitive.HEXAHEDRON, np.array([0.20, 0.16, 0.10]), a),
             ObjectSpec(ObjectPrimitive.HEXAHEDRON, np.array([0.12, 0.10, 0.06]) if on_top
                        else np.array([0.20, 0.16, 0.10]) * [1, 1, 1.6], b))
    if not on_top:
        b[2, 3] = 0.08
    spec = SceneSpec(look_at((0.55, -0.45, 0.65), (0.0, 0.05, 0.06)), boxes)
    return render_scan(spec, SceneConfig(), np.random.default_rng(0))


@pytest.mark.parametrize("on_top", [True, False], ids=["box on box", "box against box"])
def test_convexity_split_separates_touching_boxes_that_euclidean_clustering_merges(on_top):
    scan = _stack(on_top)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        euclid = segment(scan)
        convex = segment(scan, SegmentationConfig(object_split="convexity"))
    truth = scan.labels["object_id"]
    assert euclid.n_objects == 1
    scores = score_split(truth, convex.object_label)
    assert convex.n_objects == 2 and scores.found.all(), scores
    # segments never cross objects, and every object point has a segment
    lab, obj = convex.segment_label.ravel(), convex.object_label.ravel()
    for s in np.unique(lab[lab >= 0]):
        assert len(np.unique(obj[lab == s])) == 1
    assert ((obj >= 0) == (lab >= 0)).all()


def _flush_stack(seed: int = 0):
    """A 12 cm box on a 20 cm one, their fronts flush: step 1 grows one front piece over both boxes."""
    a = np.eye(4)
    a[:3, 3] = [0.0, 0.0, 0.05]
    b = np.eye(4)
    b[:3, 3] = [-0.02, -0.03, 0.13]                 # front face at y = -0.08, as the lower box's
    boxes = (ObjectSpec(ObjectPrimitive.HEXAHEDRON, np.array([0.20, 0.16, 0.10]), a),
             ObjectSpec(ObjectPrimitive.HEXAHEDRON, np.array([0.12, 0.10, 0.06]), b))
    spec = SceneSpec(look_at((0.55, -0.45, 0.65), (0.0, 0.0, 0.06)), boxes)
    return render_scan(spec, SceneConfig(), np.random.default_rng(seed))


def test_stack_cuts_separate_a_box_standing_flush_on_a_box():
    """Convexity alone cannot cut a front piece grown over two boxes; the cut at the lower top's height can."""
    scan = _flush_stack()
    truth = scan.labels["object_id"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        convex = segment(scan, SegmentationConfig(object_split="convexity"))
        stacks = segment(scan, SegmentationConfig(object_split="convexity+stacks"))
    assert convex.n_objects == 1 and not score_split(truth, convex.object_label).found.any()
    assert stacks.n_objects == 2 and score_split(truth, stacks.object_label).found.all()
    lab, obj = stacks.segment_label.ravel(), stacks.object_label.ravel()
    for s in np.unique(lab[lab >= 0]):                  # segments never cross the new objects
        assert len(np.unique(obj[lab == s])) == 1


def test_stack_cuts_change_nothing_without_a_stack():
    """Boxes side by side, and a scene of the paper's (nothing touches): the same objects with and without."""
    from repro.scene import simulate

    for scan in (_stack(False), simulate(2, SceneConfig(n_objects=6))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            a = segment(scan, SegmentationConfig(object_split="convexity"))
            b = segment(scan, SegmentationConfig(object_split="convexity+stacks"))
        assert np.array_equal(a.object_label, b.object_label)
        assert np.array_equal(a.segment_label, b.segment_label)


def test_convexity_split_keeps_simulated_scenes_as_they_are():
    from repro.scene import simulate

    for seed in (1, 2):
        scan = simulate(seed, SceneConfig(n_objects=6))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SegmentationWarning)
            convex = segment(scan, SegmentationConfig(object_split="convexity"))
        assert score_split(scan.labels["object_id"], convex.object_label).found.all()


def test_unknown_split_is_refused():
    with pytest.raises(ValueError, match="object_split must be one of"):
        SegmentationConfig(object_split="lccp")


def test_contact_scenes_touch_are_reproducible_and_go_through_the_command_line(tmp_path, capsys):
    from repro.cli import main
    from repro.contact import ContactConfig, simulate_contact
    from repro.io import load_scan

    a, b = simulate_contact(3_000_001, ContactConfig(n_groups=2)), simulate_contact(3_000_001, ContactConfig(n_groups=2))
    assert np.array_equal(a.points, b.points, equal_nan=True) and a.meta["kinds"] == b.meta["kinds"]
    objs = [o for o in a.meta["objects"]]
    assert len(objs) == len(a.meta["kinds"]) >= 2
    out = tmp_path / "c.npz"
    assert main(["simulate", "--contact", "--groups", "3", "--seed", "5", "--out", str(out)]) == 0
    scan = load_scan(out)
    assert scan.has_ground_truth and scan.meta["contact"] and len(set(scan.meta["kinds"])) >= 1
    seg = tmp_path / "s.npz"
    assert main(["segment", str(out), "--split", "convexity", "--out", str(seg)]) == 0
    assert main(["simulate", "--contact", "--groups", "0", "--out", str(out)]) == 2
    assert "n_groups must be >= 1" in capsys.readouterr().err


def test_the_commands_split_by_convexity_unless_told_otherwise(tmp_path):
    """``repro segment`` and ``repro approximate`` default to the convexity split with stack cuts; ``--split
    euclidean`` is the paper's."""
    import json

    import torch

    from repro.cli import main
    from repro.io import save_npz
    from repro.network import ShapeNets3D, save

    torch.manual_seed(0)
    model = save(ShapeNets3D(), tmp_path / "untrained.pt")     # the split, not the primitives, is under test
    scan = tmp_path / "stack.npz"
    save_npz(_stack(True), scan)
    n = {}
    for split in (None, "euclidean"):
        extra = [] if split is None else ["--split", split]
        seg = tmp_path / f"seg_{split}.npz"
        assert main(["segment", str(scan), "--out", str(seg), *extra]) == 0
        res = tmp_path / f"r_{split}.json"
        assert main(["approximate", str(scan), "--model", str(model), "--out", str(res), *extra]) == 0
        result = json.loads(res.read_text())
        n[split] = (int(np.load(seg)["object_label"].max()) + 1, len(result["objects"]), result["object_split"])
    assert n == {None: (2, 2, "convexity+stacks"), "euclidean": (1, 1, "euclidean")}


def _valley(spacing: float = 0.005):
    """Two planes meeting along a concave edge (a valley seen from above), one piece each."""
    x = np.arange(-0.05, 0.0501, spacing)
    xx, yy = np.meshgrid(x, x)
    p = np.stack([xx, yy, 1.0 - np.abs(xx)], -1).reshape(-1, 3)
    n = np.stack([-np.sign(xx) / 2 ** .5, 0 * xx, -np.ones_like(xx) / 2 ** .5], -1).reshape(-1, 3)
    i = np.arange(len(p)).reshape(xx.shape)
    e = np.concatenate([np.stack([i[:, :-1].ravel(), i[:, 1:].ravel()], 1),
                        np.stack([i[:-1].ravel(), i[1:].ravel()], 1)])
    return p, n, e, (xx.ravel() > 0).astype(int)


def test_a_connection_with_a_thin_band_is_judged_down_to_min_band_points():
    from repro.object_split import convex_groups

    p, n, e, lab = _valley()
    # within 12 mm of the boundary's middle each plane holds 8 points: measurable at
    # min_band 5 (the default), not at 15, where the split errs towards one object
    assert convex_groups(p, n, e, lab, radius=0.012).tolist() == [0, 1]
    assert convex_groups(p, n, e, lab, radius=0.012, min_band=15).tolist() == [0, 0]
    assert convex_groups(p, n, e, lab, radius=0.03, min_band=15).tolist() == [0, 1]    # a wide band: cut either way


def test_two_tops_one_above_the_other_are_never_joined_directly():
    """A lower box's top beside the upper box's, 6 cm higher: ragged normals at the occlusion edge make the
    connection look convex to :func:`convex_groups`, and the stack rule cuts it."""
    from repro.object_split import convex_groups, stacked_groups

    x, y = np.meshgrid(np.arange(0.0, 0.2, 0.005), np.arange(0.0, 0.1, 0.005))
    x, y = x.ravel(), y.ravel()
    upper = x >= 0.1
    pts = np.stack([x, y, np.where(upper, 0.16, 0.10)], 1)
    nrm = np.tile([0.0, 0.0, 1.0], (len(x), 1))
    edge = (~upper) & (x > 0.08)                              # the lower top's edge: normals tilted 5 degrees
    nrm[edge] = [-np.sin(np.radians(5)), 0.0, np.cos(np.radians(5))]
    lab = upper.astype(int)
    i = np.arange(len(x)).reshape(20, 40)
    e = np.concatenate([np.stack([i[:, :-1].ravel(), i[:, 1:].ravel()], 1),
                        np.stack([i[:-1].ravel(), i[1:].ravel()], 1)])
    assert convex_groups(pts, nrm, e, lab).tolist() == [0, 0]
    pieces, group = stacked_groups(pts, nrm, e, lab, np.array([0, 0, 1.0, 0]))
    assert pieces.tolist() == lab.tolist() and group[0] != group[1]


def _stack_cut_objects(scan):
    """Per-object scores of the convexity split with stack cuts on ``scan``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan, SegmentationConfig(object_split="convexity+stacks"))
    return score_split(scan.labels["object_id"], seg.object_label, scan.valid)


def _assert_tuning_stack_found(seed, pair):
    from repro.contact import simulate_contact
    from repro.data.seeds import CONTACT_TUNE

    assert seed in CONTACT_TUNE.seeds(40)
    scan = simulate_contact(seed)
    t = _stack_cut_objects(scan)
    assert [scan.meta["kinds"][o] for o in pair] == ["stack", "stack"]
    assert t[t.object.isin(pair)].found.all(), t


@pytest.mark.parametrize("seed", [12, 13, 39])
def test_stacks_that_the_first_stack_cuts_merged_are_found_whole(seed):
    """Tuning contact scenes (never test scenes) whose stack of boxes 0 and 1 the stack cuts of 2026-12-21
    merged: by two tops one above the other (12), by a strip of the upper box's front in the lower box's
    front piece (13), by a contact with nothing to cut (39)."""
    _assert_tuning_stack_found(seed, (0, 1))


@pytest.mark.parametrize("seed, pair", [(10, (0, 1)), (17, (0, 1)), (34, (4, 5))])
def test_stacks_whose_lower_top_shows_as_a_strip_are_found_whole(seed, pair):
    """Tuning contact scenes (never test scenes) where only a strip of the lower box's top shows and
    one step-1 piece covers both fronts: the strip's connection to it looks convex as a whole, and
    the stack cuts of 2026-12-25 merged the two boxes until a wall rising from a face became a contact."""
    _assert_tuning_stack_found(seed, pair)


@pytest.mark.parametrize("seeds, seed, obj, primitive", [("VALIDATION", 50056, 9, "sphere"),
                                                         ("TRAIN", 200, 6, "cylinder")])
def test_an_objects_own_rim_is_no_rising_wall(seeds, seed, obj, primitive):
    """Scenes of the paper's kind (validation and training seeds, not test scenes) where a piece of the
    object rises above a face of the same object along the boundary: a sphere's side above its cap
    (it slopes), a lying cylinder's end disk beside its top strip (it reaches only millimetres higher,
    by noise). Neither is a contact, and every object stays whole."""
    from repro.data import seeds as seed_ranges
    from repro.scene import SceneConfig, simulate

    assert seed in getattr(seed_ranges, seeds).seeds(300)
    scan = simulate(seed, SceneConfig())
    t = _stack_cut_objects(scan)
    assert scan.meta["objects"][obj]["primitive"] == primitive
    assert t.found.all(), t
