"""Our shape labels of the mOSD scenes, the surface rule, and the pieces of chapter 9's experiment."""

import numpy as np
import pandas as pd
import pytest

from repro import fusion, prose
from repro import real_experiment as rx
from repro import real_training
from repro.data import mosd
from repro.io import Scan
from repro.primitives import SurfacePrimitive


def test_every_object_of_every_scene_has_exactly_one_label():
    table = rx.shapes()
    labelled = set(zip(table.scene, table.object))
    seen = set()
    for s in mosd.scenes():
        ids = rx.object_ids(mosd.load(s))
        seen |= {(s, int(k)) for k in np.unique(ids[ids >= 0])}
    assert labelled == seen
    assert set(table.primitive) <= set(rx.CLASSES + (rx.OTHER,)) and set(table.pose) <= set(rx.POSES)
    assert len(mosd.scenes()) == 94 and table.scene.nunique() == 94


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.assign(primitive=["box"] + list(t.primitive[1:])), "primitive 'box' is none of"),
    (lambda t: t.assign(pose=["upside down"] + list(t.pose[1:])), "pose 'upside down' is none of"),
    (lambda t: pd.concat([t, t.head(1)]), "is labelled twice"),
    (lambda t: t.drop(columns="pose"), "missing column"),
])
def test_a_malformed_label_table_is_refused_in_one_line(tmp_path, edit, message):
    t = pd.read_csv(mosd.data_folder() / rx.SHAPES_FILE, keep_default_na=False)
    f = tmp_path / "shapes.csv"
    edit(t).to_csv(f, index=False)
    with pytest.raises(rx.LabelError, match=message) as e:
        rx.shapes(f)
    assert "\n" not in str(e.value)
    with pytest.raises(rx.LabelError, match="no such file"):
        rx.shapes(tmp_path / "none.csv")


def test_a_scene_with_an_unlabelled_object_is_refused():
    table = rx.shapes()
    with pytest.raises(ValueError, match=r"learn0: object\(s\) \[3\] have no shape label"):
        rx.labelled_scan("learn0", table[~((table.scene == "learn0") & (table.object == 3))])


def _cylinder_scan(axis, r=0.05, length=0.12):
    """A synthetic organized view (z-buffered) of a closed cylinder 1 m in front of the camera, its axis ``axis``,
    and which of its pixels show a lid."""
    h, w, f = 240, 320, 300.0
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    e1 = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    t, s = np.meshgrid(np.linspace(0, 2 * np.pi, 720), np.linspace(-length / 2, length / 2, 240))
    side = (r * np.cos(t))[..., None] * e1 + (r * np.sin(t))[..., None] * e2 + s[..., None] * a
    rr, tt = np.meshgrid(np.linspace(0, r, 80), np.linspace(0, 2 * np.pi, 360))
    caps = [(rr * np.cos(tt))[..., None] * e1 + (rr * np.sin(tt))[..., None] * e2 + sign * length / 2 * a
            for sign in (-1, 1)]
    surf = np.vstack([x.reshape(-1, 3) for x in [side] + caps]) + [0, 0, 1.0]
    on_cap = np.arange(len(surf)) >= side.size // 3
    pts, lid = np.full((h, w, 3), np.nan), np.zeros((h, w), bool)
    depth = np.full((h, w), np.inf)
    u = np.round(surf[:, 0] / surf[:, 2] * f + w / 2).astype(int)
    v = np.round(surf[:, 1] / surf[:, 2] * f + h / 2).astype(int)
    for i in np.argsort(-surf[:, 2]):            # nearest last: it wins its pixel
        if 0 <= v[i] < h and 0 <= u[i] < w:
            pts[v[i], u[i]], depth[v[i], u[i]], lid[v[i], u[i]] = surf[i], surf[i, 2], on_cap[i]
    lab = np.where(np.isfinite(depth), 20, 0).astype(np.int32)
    return Scan(points=pts.astype(np.float32), labels={"object_id": lab}), lid


def test_surface_truth_calls_a_box_rectangles_and_tells_a_lid_from_the_side():
    up = np.array([0.0, -np.cos(np.radians(50)), -np.sin(np.radians(50))])   # the table's normal, camera looking down
    box = pd.DataFrame({"object": [2], "primitive": ["hexahedron"], "pose": ["standing"]})
    scan, _ = _cylinder_scan(up)
    mine = np.asarray(scan.labels["object_id"]) == 20
    truth = rx.surface_truth(scan, box, support_normal=up)
    assert (truth[mine] == SurfacePrimitive.RECTANGLE).mean() > 0.9 and (truth[~mine] == -1).all()
    can = box.assign(primitive="cylinder")
    side_on = np.array([1.0, 0.0, 0.0])                 # lying across the view
    end_on = np.cross(up, side_on)                      # lying, pointing away from the camera
    for axis, pose in ((up, "standing"), (up, "on another object"), (side_on, "lying"), (end_on, "lying"),
                       (end_on, "on another object")):
        scan, lid = _cylinder_scan(axis)
        m = np.asarray(scan.labels["object_id"]) == 20
        truth = rx.surface_truth(scan, can.assign(pose=pose), support_normal=up)
        said_lid = truth[m] == SurfacePrimitive.DISK
        assert (said_lid == lid[m]).mean() > 0.9, (axis, pose)
        assert set(np.unique(truth[m])) <= {-1, SurfacePrimitive.DISK, SurfacePrimitive.CYLINDRICAL_SURFACE}
        assert (truth[m] == -1).mean() < 0.1             # no normal: the outline, where the window runs out


def test_the_eye_check_still_matches_the_rule():
    """If the rule or the segmentation changes, the check by eye must be made again."""
    check = rx.rule_check()
    assert len(check) >= 50 and set(check.eye) <= set(rx.EYE_LABELS)
    assert (check.rule_now == check.rule).all(), check[check.rule_now != check.rule]


def test_labelled_scan_numbers_the_objects_with_a_primitive_and_keeps_the_unorganized_on_the_grid():
    scan = rx.labelled_scan("test43")
    assert scan.points.shape == (480, 640, 3)
    objs = scan.meta["objects"]
    assert [o["mosd_object"] for o in objs] == [2, 3, 4, 5, 6, 7]     # object 8, a bowl, is other
    assert scan.meta["other_objects"] == [8]
    assert set(np.unique(scan.labels["object_id"])) == set(range(-1, len(objs)))
    sp = scan.labels["surface_primitive"]
    assert (sp[scan.labels["object_id"] < 0] == -1).all()


def test_group_table_counts_and_rates():
    t = pd.DataFrame({"group": ["boxes", "boxes", "mixed"], "truth": ["hexahedron"] * 3,
                      "found_whole": [True, False, True], "a": ["hexahedron", "cylinder", "hexahedron"]})
    g = rx.group_table(t, ["a"], {"a": "A"}).set_index("group")
    assert g.loc["boxes", "objects"] == 2 and g.loc["boxes", "A"] == 0.5 and g.loc["all", "A"] == 2 / 3
    assert g.loc["all", "found whole"] == 2 / 3


def test_an_unknown_training_set_is_refused():
    with pytest.raises(ValueError, match="training_set must be one of"):
        real_training.train_on("synthetic")


def test_paired_word_says_who_is_ahead_only_when_the_test_can_tell():
    assert prose.paired_word({"a_only": 9, "b_only": 1, "p_value": 0.02}, "A", "B").startswith("A ahead")
    assert prose.paired_word({"a_only": 1, "b_only": 9, "p_value": 0.02}, "A", "B").startswith("B ahead")
    assert prose.paired_word({"a_only": 5, "b_only": 4, "p_value": 1.0}, "A", "B").startswith("no difference")


def test_simulated_and_real_training_set_repeats_each_real_segment():
    sim, real = np.zeros((5, 2, 2, 2), np.uint8), np.ones((2, 2, 2, 2), np.uint8)
    g, y = real_training.with_real(sim, np.zeros(5, int), real, np.array([1, 2]))
    assert len(g) == 5 + 2 * real_training.REAL_REPEAT and (g[5:] == 1).all()
    assert np.bincount(y).tolist() == [5, real_training.REAL_REPEAT, real_training.REAL_REPEAT]


@pytest.fixture(scope="module")
def untrained_net():
    """An untrained network with fixed weights: its answers are arbitrary, but the same for the same segment."""
    import torch

    from repro import network

    torch.manual_seed(0)
    return network.ShapeNets3D().eval()


def test_surface_rows_are_the_rows_of_the_default_experiment_on_its_segmentation(untrained_net):
    scans = [rx.labelled_scan("learn2")]
    rows = rx.surface_rows(scans, untrained_net)
    assert list(rows.columns) == ["scene", "segment", "truth", "proposed"] and len(rows) > 0
    from repro.approximation_experiment import surface_predictions

    full = surface_predictions(scans, untrained_net, progress=False, cgal=False, workers=1)
    pd.testing.assert_frame_equal(rows, full[["scene", "segment", "truth", "proposed"]])
    assert list(rows.proposed) == rx.proposed_labels(scans, untrained_net)
    assert set(rows.scene) == {"learn2"} and rows.segment.is_unique


def test_a_smaller_step2_angle_joins_fewer_segments_and_the_sweep_scores_every_object(untrained_net):
    import dataclasses

    from repro.segmentation import SegmentationConfig

    scans = [rx.labelled_scan("learn2")]
    sweep = rx.step2_sweep(scans, untrained_net, angles=(5.0, 20.0))
    assert list(sweep.boundary_angle) == [5.0, 20.0]
    assert sweep.segments.iloc[0] >= sweep.segments.iloc[1]
    assert (sweep.objects == len(scans[0].meta["objects"])).all()
    assert (sweep.objects_right <= sweep.objects).all() and (sweep.segments_right <= sweep.segments).all()
    grouped = rx.segment_groups(rx.surface_rows(scans, untrained_net, dataclasses.replace(
        SegmentationConfig(), boundary_angle=5.0)), scans, dataclasses.replace(SegmentationConfig(), boundary_angle=5.0))
    assert grouped.found_whole.notna().all() and len(grouped) == sweep.segments.iloc[0]


def test_the_largest_step2_angle_within_five_objects_in_a_hundred_of_the_best_is_chosen():
    t = pd.DataFrame({"boundary_angle": [5.0, 10.0, 15.0, 20.0], "segments": [10, 10, 8, 4],
                      "segments_right": [6, 6, 4, 2], "objects": [97] * 4, "objects_right": [87, 87, 57, 47]})
    assert rx.choose_step2_angle(t) == 10.0
    t.loc[0, "objects_right"] = 92                   # 10 is still within 5 of 97 objects of the best
    assert rx.choose_step2_angle(t) == 10.0
    t.loc[0, "objects_right"] = 93                   # now it is not
    assert rx.choose_step2_angle(t) == 5.0
    t.loc[2, "objects_right"] = 90
    assert rx.choose_step2_angle(t) == 15.0
    assert rx.choose_step2_angle(t, slack=0.0) == 5.0    # one object of slack at least: 15 (90) is 3 short of 93
    long = rx.step2_rates(t)
    assert list(long.columns) == ["boundary_angle", "scored", "n", "successes", "rate"] and len(long) == 8
    assert long.iloc[1].to_dict() == {"boundary_angle": 5.0, "scored": "objects", "n": 97, "successes": 93,
                                      "rate": 93 / 97}


def test_network_for_recordings_is_chapter_9s_step_2_network():
    """The network for recordings at chapter 2's band shares its cache entry with the network chapter 9 trains
    at the learn split's step-2 angle (when that is :data:`REAL_SCAN_ANGLE`), and differs from chapter 2's angle's;
    ``repro approximate``'s (:func:`default_real_model`, at :data:`REAL_SCAN_BAND`) is chapter 9's last row's."""
    import dataclasses

    from repro.data.segments import DataConfig
    from repro.segmentation import SegmentationConfig

    data = DataConfig()
    at = lambda a: dataclasses.replace(data, segmentation=dataclasses.replace(SegmentationConfig(), boundary_angle=a))
    key = real_training.network_key(real_training.FOR_REAL_SCANS, real_training.real_scan_data(support_band=None))[0]
    assert key == real_training.network_key("real", at(real_training.REAL_SCAN_ANGLE))[0]
    assert key != real_training.network_key("real", at(SegmentationConfig().boundary_angle))[0]
    assert real_training.real_scan_segmentation(SegmentationConfig(object_split="convexity")).object_split == "convexity"
    chapter9 = DataConfig(n_train_scenes=150, n_val_scenes=60)          # notebook 09's full profile
    assert (real_training.network_key(real_training.FOR_REAL_SCANS, real_training.real_scan_data(chapter9))[0] ==
            real_training.network_key(real_training.FOR_REAL_SCANS, real_training.real_scan_data())[0])


def test_band_for_recordings_is_the_one_chapter_2_chose_on_the_learn_split():
    """:data:`REAL_SCAN_BAND` is what chapter 2's committed sweep over the mOSD learn split chooses, and the
    network for recordings learns from segments cut at it (its cache entry differs from the 8 mm one's)."""
    import pandas as pd

    from repro import paths
    from repro.data.segments import DataConfig
    from repro.eval.objects import chosen_setting
    from repro.segmentation import SegmentationConfig

    sweep = pd.read_csv(paths.results_dir() / "object_split_bands.csv")
    assert sweep.plane_distance.nunique() >= 4 and set(sweep.group) >= {"all", "boxes", "cylindric"}
    assert chosen_setting(sweep, "plane_distance") == real_training.REAL_SCAN_BAND
    data = real_training.real_scan_data()
    assert data.segmentation.plane_distance == real_training.REAL_SCAN_BAND
    old = real_training.real_scan_data(support_band=None)
    assert old.segmentation.plane_distance == SegmentationConfig().plane_distance == DataConfig().segmentation.plane_distance
    assert real_training.network_key("real", data)[0] != real_training.network_key("real", old)[0]


def test_rates_beside_paper_draws_a_bar_per_method_and_the_papers_ticks():
    from repro import plots_real

    t = pd.DataFrame({"method": ["proposed (surfaces + fusion)", "ours: x", "curvature"], "rate": [0.5, 0.8, 0.05],
                      "ci_low": [0.4, 0.7, 0.01], "ci_high": [0.6, 0.9, 0.1], "paper_rate": [0.947, float("nan"), None]})
    fig = plots_real.rates_beside_paper(t, {"proposed (surfaces + fusion)": "proposed"}, "t")
    ax = fig.axes[0]
    assert len(ax.patches) == 3 and [x.get_text() for x in ax.get_yticklabels()] == ["proposed", "ours: x", "curvature"]
    assert list(ax.get_yticks()) == [2, 1, 0]                 # the table's first row on top
    assert len(ax.collections[-1].get_offsets()) == 1       # one paper tick: only the proposed method has one


def test_majority_takes_two_votes_and_else_the_proposed_answer():
    assert fusion.majority("cylinder", "hexahedron", "hexahedron") == "hexahedron"
    assert fusion.majority("hexahedron", "cylinder", "hexahedron") == "hexahedron"
    assert fusion.majority("sphere", "cylinder", "hexahedron") == "sphere"       # no two agree: the network's
    assert fusion.majority("", "cylinder", "cylinder") == "cylinder"             # no answer is no vote
    assert fusion.majority("", "cylinder", "") == ""
    assert fusion.majority("sphere", "", "") == "sphere"


def test_voted_object_labels_gives_one_row_per_true_object():
    from repro.network import ShapeNets3D
    scans = [rx.labelled_scan("test0")]
    votes = rx.voted_object_labels(scans, ShapeNets3D().eval(), ShapeNets3D(n_classes=3).eval(), 0.5)
    assert list(votes.columns) == ["proposed", "end-to-end", "superquadric", "vote"]
    assert len(votes) == len(scans[0].meta["objects"])
    assert all(fusion.majority(p, e, q) == v for p, e, q, v in votes.itertuples(index=False))
