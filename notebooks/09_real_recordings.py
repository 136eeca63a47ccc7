# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.6
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Real recordings: Figures 7 and 8 on labelled Kinect scenes

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile. papermill overrides them; the smoke profile of the
# tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
test_scenes = []         # mOSD test scenes to score; empty: all of the test split here
sq_learn_scenes = []     # learn scenes the thresholds chosen here (superquadric, step 2) are learnt on; empty: all
n_train_scenes = 150     # chapter 3's simulated training set (loaded from the cache)
n_val_scenes = 60
epochs = 5
n_curvature_scenes = 150
n_superquadric_scenes = 30  # chapter 6's simulated scenes for the superquadric threshold (shown beside the real one)
real_only_epochs = 40    # the network that learns from real segments alone
n_sensor_scenes = 20     # simulated scans per sensor model set beside the real learn scenes
n_real_sensor_scenes = 45  # learn scenes whose statistics are measured (all of them)
PROFILES = {
    "smoke": {
        "test_scenes": ["test0", "test16", "test31", "test43"],
        "sq_learn_scenes": ["learn2", "learn34", "learn38"],
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
        "n_curvature_scenes": 4,
        "n_superquadric_scenes": 2,
        "real_only_epochs": 1,
        "n_sensor_scenes": 2,
        "n_real_sensor_scenes": 4,
    },
}

# %% [markdown]
# Everything so far was measured on simulated scans, where the paper's two comparisons
# hardly show (chapter 6). The paper's own Figures 7 and 8 come from real Kinect V2
# recordings, and its network learnt from real segments (Sec. 3 of the paper). This
# chapter scores the method on real recordings with object labels: the modified Object
# Segmentation Database (mOSD; Richtsfeld et al. 2012, re-annotated by S. Alexandrov, as
# published in the Point Cloud Library's data repository, BSD licence; `data/README.md`
# has the attribution). Its scenes were taken with a first-generation Kinect
# (structured light, 640 × 480) about 0.5–1.3 m from boxes, tins, mugs and mixed
# everyday objects on a table. mOSD labels which object every point belongs to; it says
# nothing of shapes, so we labelled them (below).
#
# **Splits.** mOSD has a *learn* split ({glue:md}`n_learn_scenes` scenes here) and a
# *test* split ({glue:md}`n_test_scenes` of its 65 scenes, `test0` to `test64`, are in
# this project; `data/README.md`). The learn split may train and tune; the test split only
# reports. Every number of this chapter is on the test split unless it says otherwise.
#
# **What is compared.** Every method of chapter 6, run as it is (the network of
# chapter 3 learnt from simulated Kinect V2 scans; the curvature method's class centres
# and the end-to-end network too), except that the superquadric peer's round-exponent
# threshold is learnt again on the learn split; and the proposed method with a surface
# network that learnt from real segments of the learn split, alone and together with the
# simulated ones. The segmentation is chapter 2's, unchanged: its thresholds were chosen on
# simulated scans.

# %% tags=["hide-input"]
import dataclasses
import warnings
from pathlib import Path

import pandas as pd
from IPython.display import display

from repro import network, paper, paths, plots, plots_real, prose
from repro import real_experiment as rx
from repro import real_training
from repro.approximation_experiment import (CGAL_METHOD, SUPERQUADRIC_METHOD, object_predictions,
                                            object_success_table, paired_comparison, success_table,
                                            surface_predictions)
from repro.baselines import curvature, end_to_end, superquadric
from repro.data import mosd
from repro.data.seeds import train_seeds
from repro.data.segments import DataConfig
from repro.eval import rates
from repro.pipeline import PipelineConfig
from repro.primitives import ObjectPrimitive, SurfacePrimitive
from repro.segmentation import SegmentationConfig, reused_segmentations

warnings.simplefilter("ignore")
out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
table = rx.shapes()
counts = rx.label_counts(table)
display(prose.table(counts.rename(columns={"split": "split", "group": "scene group"}), name="tab-mosd-labels", caption=(
    "Our shape labels of the mOSD objects (`data/real/mosd/shapes.csv`), per split and scene "
    "group: *objects*, the objects mOSD labels; then how many we labelled a hexahedron, a "
    "cylinder, a sphere, or *other* (bowls, the pot with handles, the hexagonal tube, packets, "
    "and one label of mOSD that joins two objects). *Other* objects are reported apart and never "
    "counted as right or wrong for a class.")))
prose.glue(n_labelled=prose.num(len(table)), n_other=prose.num((table.primitive == rx.OTHER).sum()),
           n_scenes=prose.num(table.scene.nunique()))

# %% [markdown]
# ## Shape labels
#
# We labelled all {glue:md}`n_labelled` objects of the {glue:md}`n_scenes` scenes by
# looking at each colour image with mOSD's objects outlined and numbered (the number is
# mOSD's `label // 10`): the primitive a person would approximate the object by (a box,
# a book, a carton or a DVD box is a hexahedron; a tin, a can, a mug, a jar or a tub is a
# cylinder), its pose (standing, lying, or on another object) and a note where something
# needed saying. {glue:md}`n_other` objects fit no primitive. The two contact sheets
# below show every label, so a reader can audit each one: the outline's colour is the
# label.

# %% mystnb={"figure": {"caption": "The learn split with our shape labels: every object outlined and numbered in the colour of its label (red hexahedron, blue cylinder, grey other).", "name": "fig-mosd-learn"}, "image": {"alt": "Contact sheet of the learn scenes with every object outlined in the colour of its shape label."}}
display(plots_real.as_jpeg(plots_real.contact_sheet(mosd.scenes("learn"), table)))

# %% mystnb={"figure": {"caption": "The test split with our shape labels, as above. In test46, mOSD's label 7 covers two objects (the box at the right and the dotted tub lying in front); we labelled it other.", "name": "fig-mosd-test"}, "image": {"alt": "Contact sheet of the test scenes with every object outlined in the colour of its shape label."}}
display(plots_real.as_jpeg(plots_real.contact_sheet(mosd.scenes("test"), table)))

# %% [markdown]
# ## Surface ground truth
#
# Figure 7 needs the true surface primitive of every segment. It follows from the
# object's label and the geometry (`repro.real_experiment.surface_truth`), point by
# point: a hexahedron's points lie on rectangles; a cylinder's points lie on a disk
# where their normal is within 30° of the cylinder's axis, and on the cylindrical
# surface elsewhere. The axis of a standing cylinder is the table's normal; that of a
# lying one is horizontal, the one of the two principal directions of its normals
# (projected onto the table) that they fit better; for a cylinder on another object,
# whichever of the three fits best. The normals for this come from 7 × 7 pixel windows:
# those of the segmentation's 3 × 3 windows are too rough on these recordings to tell a
# lid from the side. A segment's truth is then the majority truth of its points, as on
# simulated scans.

# %% mystnb={"figure": {"caption": "The surface ground truth on six learn scenes: rectangles red, disks green, cylindrical surfaces blue; objects labelled other and the table have none.", "name": "fig-mosd-surface-truth"}, "image": {"alt": "Six table scenes with boxes tinted red and tins tinted green on their lids and blue on their sides."}}
examples = [rx.labelled_scan(s, table) for s in ("learn2", "learn34", "learn36", "learn43", "learn38", "learn31")]
display(plots_real.as_jpeg(plots_real.surface_truth_examples(examples)))

# %% tags=["hide-input"]
check = rx.rule_check(table)
agree = int((check.eye == check.rule_now).sum())
several = int((check.eye == "several").sum())
differ = len(check) - agree - several
summary = pd.DataFrame([
    {"what we saw": "the surface primitive the rule gives", "segments": agree},
    {"what we saw": "another surface primitive", "segments": differ},
    {"what we saw": "several surfaces in one segment", "segments": several},
    {"what we saw": "all checked", "segments": len(check)}])
n_box = int((check.object_primitive == "hexahedron").sum())
n_cyl = int((check.object_primitive == "cylinder").sum())
display(prose.table(summary, name="tab-rule-check", caption=(
    "The rule checked by eye on segments of the learn split (`data/real/mosd/surface_rule_check.csv`: "
    f"{n_box} segments of boxes and {n_cyl} of cylinders drawn at random, each shown over the colour image). "
    "*Several surfaces*: the segment spans more than one surface, e.g. two faces of a box that "
    "step 2 of the segmentation joined; the rule then gives the majority, which for a box is "
    "still right.")))
prose.glue(check_n=prose.num(len(check)), check_agree=prose.num(agree), check_differ=prose.num(differ),
           check_several=prose.num(several),
           check_several_box=prose.num(((check.eye == "several") & (check.object_primitive == "hexahedron")).sum()),
           check_several_cyl=prose.num(((check.eye == "several") & (check.object_primitive == "cylinder")).sum()),
           check_n_box=prose.num(n_box), check_n_cyl=prose.num(n_cyl),
           n_learn_scenes=prose.num(len(mosd.scenes("learn"))), n_test_scenes=prose.num(len(mosd.scenes("test"))))

# %% [markdown]
# Of the {glue:md}`check_n` segments we looked at, the rule's answer is what we saw on
# {glue:md}`check_agree`; on {glue:md}`check_differ` we saw another surface (a thin band
# at the edge of a tin's lid, which the rule calls disk and which looks like the rim of
# the side). The other {glue:md}`check_several` are a finding about the segmentation
# rather than the rule: on these recordings step 2 joins the faces of a box
# ({glue:md}`check_several_box` of the {glue:md}`check_n_box` box segments) and the lid of a tin with its side
# ({glue:md}`check_several_cyl` of the {glue:md}`check_n_cyl`), which it rarely does on simulated scans
# (chapter 2). A joined segment's truth is its majority surface, which is the rectangle
# for a box and, for a tin, whichever of lid and side is larger.

# %% tags=["hide-input"]
data = DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes)
train_cfg = network.TrainConfig(epochs=epochs)
nets = {s: real_training.train_on(s, data, train_cfg, progress=False, real_only_epochs=real_only_epochs)
        for s in real_training.TRAINING_SETS}
_, real_labels, real_table = real_training.real_segments(mosd.scenes("learn"), data, progress=False)
X, y = curvature.training_features_cached(train_seeds(n_curvature_scenes))
curv = curvature.fit(X, y)
e2e, _, _ = end_to_end.train_or_load(data, train_cfg, progress=False)
REAL, BOTH = "proposed, trained on real segments", "proposed, trained on simulated + real segments"
OURS = "ours: convexity split + simulated + real network"
SQ_OURS = "ours: convexity split + superquadric"
STEP2 = "proposed, step 2's angle chosen on the learn split"
STEP2_OURS = "ours: convexity split + step 2's angle from the learn split"
STEP2_REAL = "proposed, step 2's angle from the learn split, trained on real segments"
REC = "ours: convexity split + step 2's angle from the learn split, trained on real segments"
REC_BAND = ("ours: convexity split + step 2's angle and support band from the learn split, "
            "trained on real segments")   # what repro approximate runs on recordings
VOTE = "ours: vote of the recordings' network, end-to-end 3D ShapeNets and the superquadric"
CONVEX = SegmentationConfig(object_split="convexity+stacks")   # chapter 2's, with its stack cuts
with reused_segmentations(), network.reused_likelihoods():   # every segmentation and every network's answers on it computed once
    scenes = list(test_scenes) or mosd.scenes("test")
    scans = [rx.labelled_scan(s, table) for s in scenes]
    pred = surface_predictions(scans, nets["simulated"], progress=False)
    pred[REAL] = rx.proposed_labels(scans, nets["real"])
    pred[BOTH] = rx.proposed_labels(scans, nets["simulated + real"])
    pred = rx.segment_groups(pred, scans)
    learn_scans = [rx.labelled_scan(s, table) for s in list(sq_learn_scenes) or mosd.scenes("learn")]
    sq_threshold = superquadric.choose_threshold(*superquadric.object_exponents(learn_scans))
    objects = object_predictions(scans, nets["simulated"], e2e, curv, progress=False, superquadric_threshold=sq_threshold)
    objects[REAL] = rx.proposed_object_labels(scans, nets["real"])
    objects[BOTH] = rx.proposed_object_labels(scans, nets["simulated + real"])
    objects[OURS] = rx.proposed_object_labels(scans, nets["simulated + real"], PipelineConfig(
        segmentation=CONVEX))
    sq_threshold_convex = superquadric.choose_threshold(*superquadric.object_exponents(learn_scans, CONVEX))
    objects[SQ_OURS] = [superquadric.name_of(e, sq_threshold_convex)
                        for e in superquadric.object_exponents(scans, CONVEX)[0]]
    step2_sweep = rx.step2_sweep(learn_scans, nets["simulated"])      # the learn split only
    step2_angle = rx.choose_step2_angle(step2_sweep)
    step2_cfg = dataclasses.replace(SegmentationConfig(), boundary_angle=step2_angle)
    pred_step2 = rx.segment_groups(rx.surface_rows(scans, nets["simulated"], step2_cfg, method=STEP2), scans,
                                   step2_cfg)
    objects[STEP2] = rx.proposed_object_labels(scans, nets["simulated"], PipelineConfig(segmentation=step2_cfg))
    objects[STEP2_OURS] = rx.proposed_object_labels(scans, nets["simulated"], PipelineConfig(
        segmentation=dataclasses.replace(CONVEX, boundary_angle=step2_angle)))
    step2_data = dataclasses.replace(data, segmentation=step2_cfg)     # the learn split's segments at that angle
    net_step2_real = real_training.train_on("real", step2_data, train_cfg, progress=False,
                                            real_only_epochs=real_only_epochs)
    pred_step2[STEP2_REAL] = rx.proposed_labels(scans, net_step2_real, step2_cfg)
    objects[STEP2_REAL] = rx.proposed_object_labels(scans, net_step2_real, PipelineConfig(segmentation=step2_cfg))
    net_rec = real_training.train_on(real_training.FOR_REAL_SCANS, real_training.real_scan_data(data, None),
                                     train_cfg, progress=False, real_only_epochs=real_only_epochs)   # chapter 2's band
    rec_cfg = real_training.real_scan_segmentation(CONVEX, None)
    objects[REC] = rx.proposed_object_labels(scans, net_rec, PipelineConfig(segmentation=rec_cfg))
    pred_rec = rx.segment_groups(rx.surface_rows(scans, net_rec, rec_cfg, method=REC), scans, rec_cfg)
    net_band = real_training.train_on(real_training.FOR_REAL_SCANS, real_training.real_scan_data(data), train_cfg,
                                      progress=False, real_only_epochs=real_only_epochs)   # what repro approximate runs
    band_cfg = real_training.real_scan_segmentation(CONVEX)
    objects[REC_BAND] = rx.proposed_object_labels(scans, net_band, PipelineConfig(segmentation=band_cfg))
    pred_band = rx.segment_groups(rx.surface_rows(scans, net_band, band_cfg, method=REC_BAND), scans, band_cfg)
    sq_threshold_band = superquadric.choose_threshold(*superquadric.object_exponents(learn_scans, band_cfg))
    votes = rx.voted_object_labels(scans, net_band, e2e, sq_threshold_band,
                                   PipelineConfig(segmentation=band_cfg))   # on that same split
    objects[VOTE] = list(votes.vote)
    objects = rx.with_found_whole(objects, scans)
print(f"{len(scans)} test scenes: {len(pred)} segments with a surface primitive, {len(objects)} objects "
      f"with an object primitive ({sum(len(s.meta['other_objects']) for s in scans)} other objects apart); "
      f"the real networks learnt from {len(real_labels)} segments of the {real_table.scene.nunique()} learn scenes")

# %% [markdown]
# ## The object split on these scenes
#
# Every later stage sees what the object split makes of a scene, so its quality comes
# first: against mOSD's own object labels, scored per labelled visible part as in
# chapter 2 (which also shows our convexity split, beyond the paper, beside it).

# %% tags=["hide-input"]
from repro.eval.objects import evaluate_split, split_table

split_quality = split_table(evaluate_split([mosd.load(s) for s in scenes], owner=lambda label: label // 10))
display(prose.table(prose.tidy(split_quality.set_index("group").assign(**{
    c: split_quality.set_index("group")[c].map(prose.pct)
    for c in ("found_whole", "over_segmented", "under_segmented", "weighted_overlap")}).rename(columns={
    "found_whole": "found whole", "over_segmented": "over-segmented", "under_segmented": "under-segmented",
    "weighted_overlap": "weighted overlap"})), name="tab-real-split", caption=(
    "Chapter 2's object split (Euclidean clustering, the paper's) on the test scenes of this chapter, by "
    "scene group: *objects*, mOSD's labelled visible parts of at least 100 points; *found whole*, one "
    "estimated object holds at least 80 % of the part and at most 20 % of it is anything else; "
    "*over-segmented*, not found whole and spread over several estimates; *under-segmented*, its "
    "estimate mostly something else; *weighted overlap*, the size-weighted intersection over union "
    "with its best estimate, the measure of the OSD literature.")))

# %% [markdown]
# ## Figure 7 on real recordings: surface primitives
#
# **Protocol.** As in chapter 6: the step-2 segments of at least 30 points, each scored
# against its majority truth, every method on the same segments with the same normals.
# *Found whole* restricts the count to the segments of objects that chapter 2's object
# split finds whole (one estimated object holds at least 80 % of the object's points and
# at most 20 % of it is anything else), so that the classifier is seen apart from the
# split's failures. Three networks: chapter 3's, trained on simulated scans (the
# reproduction's network, labelled as in chapter 6), one trained on the
# {glue:md}`n_real_segments` real segments of the learn split alone
# ({glue:md}`real_epochs` epochs), and one trained on chapter 3's simulated segments
# and the real ones together (each real segment four times per epoch, chapter 3's five
# epochs). These settings were fixed before the test split was scored. Two cheaper
# schedules, tried later on a hold-out of the learn split alone (one learn scene in three
# held out, `scripts/real_training_holdout.py` prints the counts), named fewer held-out
# segments right in each of the three folds: chapter 3's network trained further on
# both for two epochs, and half the epochs on real segments alone; so these stand.

# %% tags=["hide-input"]
surface_methods = ["proposed", REAL, BOTH, "RANSAC", CGAL_METHOD]
fig7_all = pd.concat([success_table(pred, surface_methods, paper.FIG7_SURFACE_PRIMITIVE),
                      success_table(pred_step2, [STEP2, STEP2_REAL], paper.FIG7_SURFACE_PRIMITIVE),
                      success_table(pred_rec, [REC], paper.FIG7_SURFACE_PRIMITIVE),
                      success_table(pred_band, [REC_BAND], paper.FIG7_SURFACE_PRIMITIVE)],
                     ignore_index=True)
fig7_whole = pd.concat([success_table(pred[pred.found_whole], surface_methods, paper.FIG7_SURFACE_PRIMITIVE),
                        success_table(pred_step2[pred_step2.found_whole], [STEP2, STEP2_REAL],
                                      paper.FIG7_SURFACE_PRIMITIVE),
                        success_table(pred_rec[pred_rec.found_whole], [REC], paper.FIG7_SURFACE_PRIMITIVE),
                        success_table(pred_band[pred_band.found_whole], [REC_BAND], paper.FIG7_SURFACE_PRIMITIVE)],
                       ignore_index=True)
cols = ["method", "n", "successes", "rate", "ci_low", "ci_high", "paper_rate"]
fig7_real = pd.concat([fig7_all[cols].assign(objects="all"), fig7_whole[cols].assign(objects="found whole")])
fig7_real.to_csv(out / "fig7_real.csv", index=False)
display(prose.table(prose.method_table(fig7_all, per_class=False), name="tab-fig7-real", caption=(
    "Surface primitives on the real test segments, all of them: *n*, the segments; *right*, those "
    "whose surface primitive the method names right; the share right with its 95 % Wilson "
    "interval; *paper*, the rate the paper reports on its own real recordings. The first row is "
    "the reproduction's network (trained on simulated scans, chapter 3). The next two rows are that network "
    "and one trained on the learn split's real segments alone, both on the segments of step 2 with its "
    "angle chosen on the learn split (below): other segments, so their *n* differs. The last two rows, "
    "*ours*: the network trained on real segments at that angle, on the segments of our convexity split "
    "(chapter 2) at it, with the desk's band of the simulated scans and with the band chosen on the "
    "learn split (chapter 2); the last is what `repro approximate` runs on recordings.")))
display(prose.table(prose.method_table(fig7_whole, per_class=False), name="tab-fig7-real-whole", caption=(
    "The same on the segments of objects that the object split finds whole (for the last two rows, our "
    "convexity split; for the others, Euclidean clustering).")))
short7 = {"proposed": "simulated", REAL: "real", BOTH: "sim. + real", CGAL_METHOD: "CGAL"}
groups7 = rx.group_table(pred, surface_methods, short7).rename(columns={"objects": "segments"})
groups7.to_csv(out / "fig7_real_groups.csv", index=False)
display(prose.table(prose.tidy(groups7.assign(**{c: groups7[c].map(prose.pct) for c in groups7.columns[2:]})
                               .set_index("group")), name="tab-fig7-real-groups", caption=(
    "Surface primitives per scene group of the test split: *segments*, the test segments with a "
    "surface primitive; *found whole*, the share of them whose object the split finds whole; then "
    "the share each method names right: the proposed method with chapter 3's network "
    "(*simulated*), with the network trained on real segments (*real*) and on both "
    "(*sim. + real*), our RANSAC and CGAL's Efficient RANSAC (`results/fig7_real_groups.csv`).")))
r7 = dict(zip(fig7_all.method, fig7_all.rate))
P7 = "proposed (3D ShapeNets surfaces)"
paired7 = [paired_comparison(pred, a, "RANSAC") for a in ("proposed", REAL, BOTH)]
prose.glue(n_real_segments=prose.num(len(real_labels)), real_epochs=prose.num(real_only_epochs),
           r7_sim=prose.pct(r7[P7]), r7_real=prose.pct(r7[REAL]), r7_both=prose.pct(r7[BOTH]),
           r7_ransac=prose.pct(r7["RANSAC"]), r7_cgal=prose.pct(r7[CGAL_METHOD]),
           v7_sim=prose.paired_word(paired7[0], "the network", "RANSAC"),
           v7_real=prose.paired_word(paired7[1], "the network", "RANSAC"),
           v7_both=prose.paired_word(paired7[2], "the network", "RANSAC"),
           gap7_both=prose.points(r7[BOTH] - r7["RANSAC"]),
           paper7_gap=prose.points(paper.FIG7_SURFACE_PRIMITIVE["proposed"] - paper.FIG7_SURFACE_PRIMITIVE["RANSAC"]),
           paper7_proposed=prose.pct(paper.FIG7_SURFACE_PRIMITIVE["proposed"]),
           paper7_ransac=prose.pct(paper.FIG7_SURFACE_PRIMITIVE["RANSAC"]),
           **{f"g7_{end}": text for end, text in prose.range_words(groups7, short7[BOTH]).items()})

# %% tags=["hide-input"] mystnb={"figure": {"caption": "Where the three networks and RANSAC err on the real test segments: rows the true surface primitive, columns the named one, each cell the count and the share of its row.", "name": "fig-7-real-confusion"}, "image": {"alt": "Four confusion matrices of surface primitives on real segments."}}
labels = [s.label for s in SurfacePrimitive]
fig = plots.confusions([(name, rates.confusion_matrix([labels.index(t) for t in pred.truth],
                                                      [labels.index(p) for p in pred[m]], 4))
                        for name, m in (("simulated", "proposed"), ("real", REAL), ("simulated + real", BOTH),
                                        ("RANSAC", "RANSAC"))], labels)

# %% [markdown]
# The reproduction's network, trained on simulated scans, names
# {glue:md}`r7_sim` of the real segments right, against the paper's
# {glue:md}`paper7_proposed`; our RANSAC names {glue:md}`r7_ransac` right; on the same
# segments, {glue:md}`v7_sim`. The network's main error is calling box faces cylindrical
# surfaces (the confusion matrices above). Real segments in training, which is what the
# paper did, move it most: trained on real segments alone it names {glue:md}`r7_real`
# right, and against RANSAC {glue:md}`v7_real`; trained on both, {glue:md}`r7_both`, and
# against RANSAC {glue:md}`v7_both`. Per scene group, the network trained on both names
# from {glue:md}`g7_low` to {glue:md}`g7_high` right (the table above).
# RANSAC itself is far above the paper's {glue:md}`paper7_ransac`; CGAL's Efficient
# RANSAC names {glue:md}`r7_cgal` right.

# %% [markdown]
# ## Figure 8 on real recordings: object primitives
#
# **Protocol.** As in chapter 6: every labelled object with a primitive is matched to the
# estimated object holding most of its points; a method's answer for that estimate is
# scored against the label, no answer counts as a failure. *All objects* is the method
# as a user gets it, split included; *found whole* only the objects that the split finds
# whole. The curvature method and end-to-end 3D ShapeNets are chapter 6's, trained on
# simulated scans; the superquadric peer's threshold, learnt on the learn split's
# objects, is {glue:md}`sq_threshold_real` (chapter 6's, on simulated scenes,
# {glue:md}`sq_threshold_sim`).

# %% tags=["hide-input"]
object_methods = ["curvature", CGAL_METHOD, SUPERQUADRIC_METHOD, "end-to-end 3D ShapeNets", "proposed", REAL, BOTH]
fig8_all = object_success_table(objects, object_methods + [OURS, SQ_OURS, STEP2, STEP2_REAL, STEP2_OURS, REC,
                                                          REC_BAND, VOTE],
                                paper.FIG8_OBJECT_PRIMITIVE)
fig8_whole = object_success_table(objects[objects.found_whole], object_methods + [STEP2, STEP2_REAL],
                                  paper.FIG8_OBJECT_PRIMITIVE)
fig8_real = pd.concat([fig8_all[cols].assign(objects="all"), fig8_whole[cols].assign(objects="found whole")])
fig8_real.to_csv(out / "fig8_real.csv", index=False)
display(prose.table(prose.method_table(fig8_all, per_class=False), name="tab-fig8-real", caption=(
    "Object primitives of the labelled test objects, all of them: *n*, the objects with a primitive; "
    "*right*, those the method names right; the share right with its 95 % Wilson interval; *paper*, "
    "the paper's rate on its own real recordings. The superquadric peer and the rows named *ours* go "
    "beyond the paper. The first two of those: chapter 2's convexity split (with its stack cuts) in place of Euclidean clustering, "
    "with the network trained on simulated and real segments, and with the superquadric peer (its "
    "threshold learnt again on the learn split's convexity-split objects). The last five: step 2 "
    "with its angle chosen on the learn split (below) and Euclidean clustering (the paper's method "
    "with another threshold), with chapter 3's network and with one trained on the learn split's "
    "real segments at that angle; chapter 3's network at that angle with the convexity split; and "
    "the network trained on real segments at that angle with the convexity split, at the simulated "
    "scans' support band and at the band chosen on the learn split (chapter 2), that last one what `repro "
    "approximate` runs on recordings. The very last: the majority vote of that network, end-to-end 3D "
    "ShapeNets and the superquadric peer on the same split (below).")))
display(prose.table(prose.method_table(fig8_whole, per_class=False), name="tab-fig8-real-whole", caption=(
    "The same on the objects that the object split finds whole.")))
P8 = "proposed (surfaces + fusion)"
short = {"proposed": "proposed (simulated)", REAL: "proposed (real)", BOTH: "proposed (simulated + real)",
         "end-to-end 3D ShapeNets": "end-to-end", CGAL_METHOD: "CGAL", OURS: "ours (convexity split)",
         SUPERQUADRIC_METHOD: "superquadric", SQ_OURS: "ours (convexity split + superquadric)",
         STEP2: "proposed (step 2 from learn)", STEP2_OURS: "ours (convexity split + step 2 from learn)",
         STEP2_REAL: "proposed (step 2 from learn, real)", REC: "ours (convexity split + step 2 from learn, real)",
         REC_BAND: "ours (convexity split + step 2 and band from learn, real)",
         VOTE: "ours (vote of three)"}
groups = rx.group_table(objects, ["proposed", REAL, BOTH, "end-to-end 3D ShapeNets", SUPERQUADRIC_METHOD, OURS,
                                  SQ_OURS, STEP2, STEP2_REAL, STEP2_OURS, REC, REC_BAND, VOTE], short)
groups.to_csv(out / "fig8_real_groups.csv", index=False)
narrow = {short[m]: h for m, h in (("proposed", "simulated"), (REAL, "real"), (BOTH, "sim. + real"),
                                    ("end-to-end 3D ShapeNets", "end-to-end"), (SUPERQUADRIC_METHOD, "superq."),
                                    (OURS, "ours"), (SQ_OURS, "ours + superq."), (STEP2, "step 2"),
                                    (STEP2_REAL, "step 2 + real"), (STEP2_OURS, "ours + step 2"),
                                    (REC, "ours + step 2 + real"), (REC_BAND, "ours + step 2 + band + real"),
                                    (VOTE, "vote of three"))}
display(prose.table(prose.tidy(groups.assign(**{c: groups[c].map(prose.pct) for c in groups.columns[2:]})
                               .set_index("group").rename(columns=narrow)), name="tab-fig8-real-groups", caption=(
    "Object primitives per scene group of the test split: *objects*, the labelled objects with a "
    "primitive; *found whole*, the share the object split finds whole; then the share each method "
    "names right, split included: the proposed method with chapter 3's network (*simulated*), with "
    "the network trained on real segments (*real*) and on both (*sim. + real*), end-to-end 3D "
    "ShapeNets, the superquadric peer (*superq.*), *ours*, the network trained on both with our "
    "convexity split in place of the paper's, *ours + superq.*, the superquadric peer on our "
    "convexity split, *step 2*, chapter 3's network with step 2's angle from the learn split, "
    "*step 2 + real*, the same angle with the network trained on the learn split's real segments at it, "
    "*ours + step 2*, chapter 3's network at that angle with our convexity split, *ours + step 2 + "
    "real*, the network trained on real segments at that angle with our convexity split, and *ours + "
    "step 2 + band + real*, the same at the support band chosen on the learn split (what `repro "
    "approximate` runs on recordings), and *vote of three*, the majority of that network, end-to-end "
    "3D ShapeNets and the superquadric peer on the same split (`results/fig8_real_groups.csv`).")))
r8, w8 = dict(zip(fig8_all.method, fig8_all.rate)), dict(zip(fig8_whole.method, fig8_whole.rate))
paired8 = [paired_comparison(objects, m, "end-to-end 3D ShapeNets") for m in ("proposed", REAL, BOTH)]
g = groups.set_index("group")
prose.glue(r8_sim=prose.pct(r8[P8]), r8_real=prose.pct(r8[REAL]), r8_both=prose.pct(r8[BOTH]),
           r8_e2e=prose.pct(r8["end-to-end 3D ShapeNets"]), r8_cgal=prose.pct(r8[CGAL_METHOD]),
           r8_curv=prose.pct(r8["curvature"]), r8_ours=prose.pct(r8[OURS]),
           r8_sq=prose.pct(r8[SUPERQUADRIC_METHOD]), w8_sq=prose.pct(w8[SUPERQUADRIC_METHOD]),
           sq_threshold_real=prose.num(sq_threshold, 2), sq_threshold_convex=prose.num(sq_threshold_convex, 2),
           r8_sq_ours=prose.pct(r8[SQ_OURS]),
           sq_ours_stacked=prose.pct(g[short[SQ_OURS]].get("stacked boxes", float("nan"))),
           v8_sq_ours=prose.paired_word(paired_comparison(objects, SQ_OURS, OURS), "the superquadric",
                                        "the network"),
           sq_threshold_sim=prose.num(superquadric.threshold_from_scenes(train_seeds(n_superquadric_scenes),
                                                                         progress=False), 2),
           v8_sq_both=prose.paired_word(paired_comparison(objects, SUPERQUADRIC_METHOD, BOTH), "the superquadric peer",
                                        "the proposed method"),
           v8_sq_e2e=prose.paired_word(paired_comparison(objects, SUPERQUADRIC_METHOD, "end-to-end 3D ShapeNets"),
                                       "the superquadric peer", "end-to-end 3D ShapeNets"),
           v8_ours=prose.paired_word(paired_comparison(objects, OURS, "end-to-end 3D ShapeNets"), "ours",
                                     "end-to-end 3D ShapeNets"),
           v8_ours_both=prose.paired_word(paired_comparison(objects, OURS, BOTH), "the convexity split",
                                          "Euclidean clustering"),
           ours_stacked=prose.pct(g[short[OURS]].get("stacked boxes", float("nan"))), w8_sim=prose.pct(w8[P8]), w8_both=prose.pct(w8[BOTH]),
           w8_e2e=prose.pct(w8["end-to-end 3D ShapeNets"]),
           v8_sim=prose.paired_word(paired8[0], "the proposed method", "end-to-end 3D ShapeNets"),
           v8_real=prose.paired_word(paired8[1], "the proposed method", "end-to-end 3D ShapeNets"),
           v8_both=prose.paired_word(paired8[2], "the proposed method", "end-to-end 3D ShapeNets"),
           gain8=prose.points(r8[BOTH] - r8[P8]), gain7=prose.points(r7[BOTH] - r7[P7]),
           v8_real_both=prose.paired_word(paired_comparison(objects, BOTH, REAL), "simulated + real", "real alone"),
           v7_real_both=prose.paired_word(paired_comparison(pred, BOTH, REAL), "simulated + real", "real alone"),
           found_all=prose.pct(objects.found_whole.mean()),
           found_stacked=prose.pct(g["found whole"].get("stacked boxes", float("nan"))),
           found_boxes=prose.pct(g["found whole"].get("boxes", float("nan"))),
           paper8_proposed=prose.pct(paper.FIG8_OBJECT_PRIMITIVE["proposed"]),
           paper8_e2e=prose.pct(paper.FIG8_OBJECT_PRIMITIVE["end-to-end 3D ShapeNets"]))

# %% tags=["hide-input"] mystnb={"figure": {"caption": "Figure 8 on the real test split: the share of all labelled test objects each method names right, split included, with its 95 % Wilson interval; the black tick is the paper's rate on its own recordings where it reports one; blue bars, ours (beyond the paper). The rows and names as in the tables above (`results/fig8_real.png`).", "name": "fig-8-real-bars"}, "image": {"alt": "Horizontal bars of the object-primitive success rate of every method on the real test objects, with the paper's rates marked."}}
fig = plots_real.rates_beside_paper(fig8_all, {P8: short["proposed"], **short}, "Object primitives, real test split")
fig.savefig(out / "fig8_real.png", dpi=110)

# %% tags=["hide-input"] mystnb={"figure": {"caption": "Where the object methods err on the real test objects: rows our label, columns the named primitive (none: no answer, e.g. the object's estimate went to another object's primitive or to nothing).", "name": "fig-8-real-confusion"}, "image": {"alt": "Confusion matrices of object primitives on real objects for five methods."}}
olabels = [o.label for o in ObjectPrimitive] + ["none"]
fig = plots.confusions([(name, rates.confusion_matrix([olabels.index(t) for t in objects.truth],
                                                      [olabels.index(p or "none") for p in objects[m]], 4))
                        for name, m in (("proposed (simulated)", "proposed"), ("proposed (simulated + real)", BOTH),
                                        ("end-to-end", "end-to-end 3D ShapeNets"), ("CGAL", CGAL_METHOD),
                                        ("superquadric", SUPERQUADRIC_METHOD))], olabels)

# %% [markdown]
# **The two networks with real segments in training.** Between them, on surfaces:
# {glue:md}`v7_real_both`; on objects: {glue:md}`v8_real_both`. Neither is what `repro
# approximate` runs on recordings at chapter 2's step 2: the next section chooses step
# 2's angle again, and what the command runs follows at its end. Simulated scans keep
# chapter 3's network, as in chapters 4 to 8.

# %% [markdown]
# ## Step 2 on these recordings
#
# The eye check above found step 2 joining the faces of a box and the lid of a tin with
# its side on these recordings. Step 2 joins two neighbouring step-1 segments when their
# normals agree within a boundary angle along most of their shared boundary (chapter 2).
# The paper gives no value; chapter 2 chose 20° on simulated Kinect V2 scans, whose
# normals are much less noisy than these (the sensor section below). So we chose the
# angle again, on the learn split alone and with chapter 3's network, which has seen no
# real scan: the largest angle (the least change from chapter 2's) that names as many
# learn objects right as the best one, give or take five objects in a hundred (as many
# as another CPU's network names differently on these scans, the Reproducibility page). Everything else is the
# paper's method as in the first rows of the tables above.

# %% tags=["hide-input"]
rx.step2_rates(step2_sweep).to_csv(out / "real_step2_sweep.csv", index=False)
display(prose.table(prose.tidy(step2_sweep.assign(**{
    "segments right": (step2_sweep.segments_right / step2_sweep.segments).map(prose.pct),
    "objects right": (step2_sweep.objects_right / step2_sweep.objects).map(prose.pct)})
    .rename(columns={"boundary_angle": "step 2's angle (°)", "segments_right": "segments named right",
                     "objects_right": "objects named right"}).set_index("step 2's angle (°)")),
    name="tab-step2-sweep", caption=(
    "Step 2's boundary angle on the learn split, with chapter 3's network (trained on simulated scans "
    "only) and Euclidean clustering: *segments*, the step-2 segments with a surface primitive (fewer "
    "where step 2 joins more); *objects*, the labelled learn objects with a primitive; the counts and "
    "shares named right (`results/real_step2_sweep.csv`). The angle chosen is the one used on the "
    "test split below.")))
base20 = step2_sweep.set_index("boundary_angle").loc[SegmentationConfig().boundary_angle]
best = step2_sweep.set_index("boundary_angle").loc[step2_angle]
w7 = dict(zip(fig7_whole.method, fig7_whole.rate))
prose.glue(step2_angle=prose.num(step2_angle, 0), step2_default=prose.num(SegmentationConfig().boundary_angle, 0),
           s2_learn_obj=f"{int(best.objects_right)} of {int(best.objects)}",
           s2_learn_obj20=f"{int(base20.objects_right)}",
           s2_learn_seg=f"{int(best.segments)}", s2_learn_seg20=f"{int(base20.segments)}",
           r8_step2=prose.pct(r8[STEP2]), w8_step2=prose.pct(w8[STEP2]), r8_step2_ours=prose.pct(r8[STEP2_OURS]),
           r7_step2=prose.pct(r7[STEP2]), w7_step2=prose.pct(w7[STEP2]),
           v8_step2=prose.paired_word(paired_comparison(objects, STEP2, "proposed"), f"step 2 at {step2_angle:.0f}°",
                                      f"at {SegmentationConfig().boundary_angle:.0f}°"),
           v8_step2_e2e=prose.paired_word(paired_comparison(objects, STEP2, "end-to-end 3D ShapeNets"),
                                          "the proposed method", "end-to-end 3D ShapeNets"),
           v8_step2_both=prose.paired_word(paired_comparison(objects, STEP2, BOTH), "the angle from the learn split",
                                           "real segments in training"),
           v8_step2_ours=prose.paired_word(paired_comparison(objects, STEP2_OURS, STEP2), "the convexity split",
                                           "Euclidean clustering"),
           r8_step2_real=prose.pct(r8[STEP2_REAL]), w8_step2_real=prose.pct(w8[STEP2_REAL]),
           r7_step2_real=prose.pct(r7[STEP2_REAL]), r7_rec=prose.pct(r7[REC_BAND]), w7_rec=prose.pct(w7[REC_BAND]),
           v8_step2_real=prose.paired_word(paired_comparison(objects, STEP2_REAL, REAL), f"at {step2_angle:.0f}°",
                                           f"at {SegmentationConfig().boundary_angle:.0f}°"),
           n_step2_real=prose.num(net_step2_real.meta["n_train_segments"]),
           gain8_step2=prose.points(r8[STEP2] - r8[P8]))
rec_angle = real_training.REAL_SCAN_ANGLE
agree = ((votes.proposed == votes["end-to-end"]) & (votes.proposed == votes.superquadric)).values
prose.glue(rec_angle=prose.num(rec_angle, 0),
           rec_same=("the angle this section's sweep chooses" if step2_angle == rec_angle else
                     f"this run's sweep chose {step2_angle:.0f}° instead, so the command no longer runs the learn "
                     f"split's choice"),
           r8_rec8=prose.pct(r8[REC]), r7_rec8=prose.pct(r7[REC]),
           v8_rec_split=prose.paired_word(paired_comparison(objects, REC, STEP2_REAL), "the convexity split",
                                          "Euclidean clustering"),
           rec_band_mm=f"{1e3 * real_training.REAL_SCAN_BAND:g}",
           rec_band_default_mm=f"{1e3 * SegmentationConfig().plane_distance:g}",
           r8_rec=prose.pct(r8[REC_BAND]),
           rec_groups=", ".join(f"{k} {prose.pct(v)}" for k, v in g[short[REC_BAND]].drop("all").items()),
           v8_rec_band=prose.paired_word(paired_comparison(objects, REC_BAND, REC), "the learn split's band",
                                         "the simulated scans'"),
           v8_rec_e2e=prose.paired_word(paired_comparison(objects, REC_BAND, "end-to-end 3D ShapeNets"), "ours",
                                        "end-to-end 3D ShapeNets"),
           v8_rec_sq=prose.paired_word(paired_comparison(objects, REC_BAND, SQ_OURS), "the network",
                                       "the superquadric peer"),
           r8_vote=prose.pct(r8[VOTE]), vote_agree=prose.pct(agree.mean()),
           vote_agree_right=prose.pct((votes.vote == objects.truth.values)[agree].mean()), sq_threshold_band=prose.num(sq_threshold_band, 2),
           vote_groups=", ".join(f"{k} {prose.pct(v)}" for k, v in g[short[VOTE]].drop("all").items()),
           v8_vote_rec=prose.paired_word(paired_comparison(objects, VOTE, REC_BAND), "the vote", "the network alone"),
           v8_vote_sq=prose.paired_word(paired_comparison(objects, VOTE, SQ_OURS), "the vote",
                                        "the superquadric peer alone"),
           v8_vote_e2e=prose.paired_word(paired_comparison(objects, VOTE, "end-to-end 3D ShapeNets"), "the vote",
                                         "end-to-end 3D ShapeNets"),
           vote_paper=("reaches" if r8[VOTE] >= paper.FIG8_OBJECT_PRIMITIVE["proposed"] else "stays below"))

# %% [markdown]
# At {glue:md}`step2_angle`° step 2 leaves {glue:md}`s2_learn_seg` learn segments
# where at {glue:md}`step2_default`° it leaves {glue:md}`s2_learn_seg20`, and chapter 3's
# network then names {glue:md}`s2_learn_obj` learn objects right (at
# {glue:md}`step2_default`°: {glue:md}`s2_learn_obj20`). On the test split, with the
# angle fixed before it was scored, the same network names {glue:md}`r8_step2` of all
# objects right ({glue:md}`w8_step2` of those found whole), against {glue:md}`r8_sim` at
# {glue:md}`step2_default`°: {glue:md}`v8_step2`. Against end-to-end 3D ShapeNets,
# {glue:md}`v8_step2_e2e`; against the network trained on simulated and real segments
# (at {glue:md}`step2_default`°), {glue:md}`v8_step2_both`. With our convexity split in
# place of Euclidean clustering it names {glue:md}`r8_step2_ours` right
# ({glue:md}`v8_step2_ours`). On surfaces it names {glue:md}`r7_step2` of its own
# segments right ({glue:md}`w7_step2` of those of objects found whole); those are other
# segments than the first rows', so the two rates do not compare one to one. So much of
# what looked like the simulated network failing on real scans was step 2 handing it
# segments that span two faces, a kind of segment it never saw in training.
#
# The network trained on the learn split's real segments at that angle (its
# {glue:md}`n_step2_real` segments; the network of the first rows learnt from
# {glue:md}`n_real_segments` at {glue:md}`step2_default`°) names {glue:md}`r8_step2_real` of
# all test objects right ({glue:md}`w8_step2_real` of those found whole) and
# {glue:md}`r7_step2_real` of its segments; against the network trained on real
# segments at {glue:md}`step2_default`°, {glue:md}`v8_step2_real`.
#
# **What `repro approximate` runs on recordings.** On a recording (a `.pcd` or `.ply`
# file, or an mOSD scene; `--network auto`, the default) the command runs step 2 at
# {glue:md}`rec_angle`° (`repro.real_training.REAL_SCAN_ANGLE`, {glue:md}`rec_same`), the
# desk's band at {glue:md}`rec_band_mm` mm (`repro.real_training.REAL_SCAN_BAND`, the band
# that chapter 2 chooses on the learn split), the network trained on the learn split's
# real segments cut at that angle and band, and our convexity split with stack cuts: the
# last row of the tables above. We chose the network on the learn split alone, in a
# three-fold hold-out (`scripts/real_default_holdout.py`: one learn scene in three held
# out, the networks trained on the other scenes' segments; run at the simulated scans'
# band, {glue:md}`rec_band_default_mm` mm): there it named more held-out objects right than
# chapter 3's network at the same angle, and as many, give or take one object, as a
# network trained on simulated and real segments at it, which takes five times as long to
# train; the two object splits named about as many right, and the convexity split is the
# one that separates objects that touch (chapter 2). On the test split it names
# {glue:md}`r8_rec` of the objects right (by scene group: {glue:md}`rec_groups`), and
# {glue:md}`r7_rec` of its own segments ({glue:md}`w7_rec` of those of objects the
# convexity split finds whole; the paper: {glue:md}`paper7_proposed`). At the simulated
# scans' band (the row before it) the same recipe names {glue:md}`r8_rec8` of the objects
# right and {glue:md}`r7_rec8` of its segments: {glue:md}`v8_rec_band`. The convexity split
# against Euclidean clustering, both at that band: {glue:md}`v8_rec_split`; against end-to-end 3D
# ShapeNets: {glue:md}`v8_rec_e2e`; against the superquadric peer on the convexity split:
# {glue:md}`v8_rec_sq`. Simulated scans keep chapter 3's network, chapter 2's angle and its band;
# `--network real` or `--network simulated` chooses either for any scan.
#
# **A vote of three** (beyond the paper). The network, end-to-end 3D ShapeNets and the
# superquadric peer name a primitive from different evidence (the segments' voxels one
# surface at a time, the whole object's voxels, one fitted superquadric's two exponents), and
# on the convexity split at the learn split's band they all three name the same
# primitive for only {glue:md}`vote_agree` of the test objects. So the last row lets them
# vote on each object of that split: the primitive that two of the three name wins, and
# where all three differ, the network's (`repro.fusion.majority`; where the
# three agree they are right for {glue:md}`vote_agree_right` of those objects). The rule has nothing to tune; the superquadric's
# threshold is learnt again on the learn split's objects at this split
# ({glue:md}`sq_threshold_band`). It names {glue:md}`r8_vote` of the test objects right
# (by scene group: {glue:md}`vote_groups`): against the network alone,
# {glue:md}`v8_vote_rec`; against the superquadric peer alone on the convexity split,
# {glue:md}`v8_vote_sq`; against end-to-end 3D ShapeNets, {glue:md}`v8_vote_e2e`. It
# {glue:md}`vote_paper` the paper's {glue:md}`paper8_proposed`. The vote only names a
# primitive; the size, pose and grasp that `repro approximate` returns stay the
# network's.

# %% [markdown]
# ## Failures
#
# Objects found whole that the reproduction's network (trained on simulated scans) names
# wrong, then those that the network trained on simulated and real segments still
# names wrong, and last those that `repro approximate` names wrong on recordings (any
# object, found whole by our convexity split or not): each object outlined in magenta in
# the colour image, our label above it.

# %% mystnb={"figure": {"caption": "Objects found whole that the proposed method with chapter 3's network (trained on simulated scans) names wrong: the first eight of the test split.", "name": "fig-real-failures-sim"}, "image": {"alt": "Eight crops of real objects, mostly boxes, with the wrong primitive the method named."}}
whole = objects[objects.found_whole]
wrong = whole[whole["proposed"] != whole.truth]
fig = plots_real.object_failures(wrong.head(8), "proposed")
fig.savefig(out / "real_failures.png", dpi=110)
display(plots_real.as_jpeg(fig))

# %% mystnb={"figure": {"caption": "Objects found whole that the network trained on simulated and real segments still names wrong: the first eight of the test split.", "name": "fig-real-failures-both"}, "image": {"alt": "Crops of real objects that the network trained with real segments names wrong."}}
wrong_both = whole[whole[BOTH] != whole.truth]
display(plots_real.as_jpeg(plots_real.object_failures(wrong_both.head(8), BOTH)))

# %% mystnb={"figure": {"caption": "Objects that `repro approximate` names wrong on recordings (our convexity split, step 2's angle and the desk's band from the learn split, the network trained on real segments cut at them): the first eight of the test split, found whole or not.", "name": "fig-real-failures-rec"}, "image": {"alt": "Crops of real objects that the command's default setting for recordings names wrong."}}
wrong_rec = objects[objects[REC_BAND] != objects.truth]
display(plots_real.as_jpeg(plots_real.object_failures(wrong_rec.head(8), REC_BAND)))

# %% [markdown]
# ## The sensor: real and simulated scans side by side
#
# The simulated training scans come from a Kinect V2 model (chapter 1); these recordings
# from a first-generation Kinect, which measures disparity in steps and so returns
# depths in steps that grow with the square of the distance. `repro.camera.KinectV1Noise`
# models it: the axial and lateral noise that Nguyen, Izadi and Lovell (2012) fitted for
# that sensor, disparity in eighths of a pixel over a 7.5 cm baseline (Khoshelham and
# Elberink 2012), depths stored in whole millimetres as mOSD stores them, and dropouts
# at grazing angles and next to depth edges (`repro simulate --sensor kinect1`). The
# table below sets the learn scenes beside simulated scans of both sensors on four
# statistics measured the same way on each (`repro.data.statistics.sensor_statistics`);
# the simulated camera stands 0.6–1.3 m from the objects, as in mOSD. The one setting
# chosen here, the width of the dropout band at depth edges (one pixel), was chosen
# against the learn scenes.

# %% tags=["hide-input"]
import numpy as np

from repro.data.statistics import depth_level_gaps, sensor_statistics
from repro.scene import SceneConfig, simulate, with_sensor

near = dataclasses.replace(SceneConfig(), distance=(0.6, 1.3))
sensor_scans = {"real (mOSD learn)": [mosd.load(s) for s in mosd.scenes("learn")[:n_real_sensor_scenes]],
                "simulated first Kinect": [simulate(s, with_sensor(near, "kinect1")) for s in range(n_sensor_scenes)],
                "simulated Kinect V2": [simulate(s, near) for s in range(n_sensor_scenes)]}
stats = pd.DataFrame({k: pd.DataFrame([sensor_statistics(x) for x in v]).median() for k, v in sensor_scans.items()})
stats.index = ["table plane residual (RMS, mm)", "depth step at 0.9–1.1 m (mm)",
               "pixels missing just outside objects", "normal noise on the table (median, °)"]
stats.to_csv(out / "sensor_statistics.csv", index_label="measure")
shown = stats.copy().astype(object)
for k in shown.columns:
    shown[k] = [prose.num(stats[k].iloc[0], 2), prose.num(stats[k].iloc[1], 1), prose.pct(stats[k].iloc[2]),
                prose.num(stats[k].iloc[3], 1)]
display(prose.table(shown, name="tab-sensor-statistics", caption=(
    "Real recordings and simulated scans of both sensor models on the same statistics, the median "
    "over scenes: the RMS distance of the table's points from their fitted plane; the median gap "
    "between the depth levels that occur at 0.9–1.1 m; the share of pixels without a return within "
    "four pixels outside an object's outline; the median angle between the table's 3 × 3-pixel "
    "normals and its plane. `results/sensor_statistics.csv`.")))
prose.glue(rms_real=prose.num(stats.iloc[0, 0], 1), rms_v1=prose.num(stats.iloc[0, 1], 1),
           rms_v2=prose.num(stats.iloc[0, 2], 1), nn_real=prose.num(stats.iloc[3, 0], 1),
           nn_v1=prose.num(stats.iloc[3, 1], 1), nn_v2=prose.num(stats.iloc[3, 2], 1),
           miss_real=prose.pct(stats.iloc[2, 0]), miss_v1=prose.pct(stats.iloc[2, 1]),
           miss_v2=prose.pct(stats.iloc[2, 2]))

# %% tags=["hide-input"] mystnb={"figure": {"caption": "The gaps between occupied depth levels at 0.9\u20131.1 m, over all scans of each set: the first Kinect's (real and simulated) come in 2\u20133 mm steps, the simulated Kinect V2's depths are continuous.", "name": "fig-sensor-depth-steps"}, "image": {"alt": "Three histograms of depth-level gaps: real and simulated first Kinect at 2 to 3 mm, Kinect V2 near zero."}}
import matplotlib.pyplot as plt

fig, axes = plt.subplots(1, 3, figsize=(plots.PAGE_WIDTH, 2.4), sharey=True, constrained_layout=True)
for ax, (name, scans_k) in zip(axes, sensor_scans.items()):
    gaps = 1000 * np.concatenate([depth_level_gaps(x) for x in scans_k])
    ax.hist(np.clip(gaps, 0, 6), bins=np.arange(0, 6.25, 0.25), weights=np.full(len(gaps), 1 / max(len(gaps), 1)),
            color="tab:blue")
    ax.set_title(name, fontsize=9)
    ax.set_xlabel("level gap (mm)")
_ = axes[0].set_ylabel("share of gaps")

# %% [markdown]
# The disparity steps are where the first Kinect model does what the Kinect V2 model
# cannot: real and simulated first-Kinect depths come in the same 2–3 mm levels at 1 m.
# Where it still differs: the published noise is larger than these recordings' (table
# residual {glue:md}`rms_v1` mm simulated against {glue:md}`rms_real` mm real, normal
# noise {glue:md}`nn_v1`° against {glue:md}`nn_real`°; the sensor's own smoothing, or a
# better-behaved table than Nguyen et al.'s targets, may explain it), and pixels go
# missing next to objects at a similar but not equal rate ({glue:md}`miss_v1` against
# {glue:md}`miss_real`), though the real sensor loses them on one side of an object, in
# the projector's shadow, which the model does not know. The Kinect V2 model is smoother
# than both ({glue:md}`rms_v2` mm, {glue:md}`nn_v2`°). Training the network on simulated
# first-Kinect scans is the next step this model makes possible; it is not done yet.

# %% [markdown]
# ## What holds on real data, and what does not
#
# **Object primitives (Figure 8).** As a user gets it, split included, the
# reproduction's proposed method names {glue:md}`r8_sim` of the labelled test objects
# right, far below the paper's {glue:md}`paper8_proposed`; end-to-end 3D ShapeNets names
# {glue:md}`r8_e2e` right and CGAL {glue:md}`r8_cgal`; on the same objects,
# {glue:md}`v8_sim`. The curvature method, whose class centres were learnt from
# simulated curvatures, names {glue:md}`r8_curv` right; we think the first Kinect's depth
# steps and rougher normals (the sensor section below) make surfaces look far more
# curved at its five-pixel scale than the simulated Kinect V2's. Two causes stack. The object split finds only
# {glue:md}`found_all` of the objects whole ({glue:md}`found_boxes` in the scenes of
# single boxes, {glue:md}`found_stacked` of stacked boxes: Euclidean clustering joins
# whatever touches; chapter 2), and on the objects it does find whole the
# simulated-trained network still names only {glue:md}`w8_sim` right, mostly calling
# boxes cylinders (the failures above). With real segments in training the proposed
# method names {glue:md}`r8_both` right overall and {glue:md}`w8_both` of the objects
# found whole, against end-to-end's {glue:md}`r8_e2e` and {glue:md}`w8_e2e`. Over all
# objects against end-to-end, trained on simulated and real segments:
# {glue:md}`v8_both`; trained on real segments alone: {glue:md}`v8_real`.
#
# **Beyond the paper: the convexity split.** With chapter 2's convexity split (with its
# stack cuts) in place of Euclidean clustering (and the network trained on simulated and real segments),
# {glue:md}`r8_ours` of the objects are named
# right, {glue:md}`ours_stacked` of the stacked boxes. Against the same network with the
# paper's split: {glue:md}`v8_ours_both`; against end-to-end 3D ShapeNets (with the
# paper's split): {glue:md}`v8_ours`.
#
# **The superquadric peer.** One superquadric per object, its exponents naming the
# primitive, names {glue:md}`r8_sq` of the objects right ({glue:md}`w8_sq` of those found
# whole), with the paper's split and no learning beyond one threshold. Against the
# proposed method trained on simulated and real segments: {glue:md}`v8_sq_both`; against
# end-to-end 3D ShapeNets: {glue:md}`v8_sq_e2e`. On our convexity split (its threshold,
# {glue:md}`sq_threshold_convex`, learnt again on the learn split's objects), it names
# {glue:md}`r8_sq_ours` right, {glue:md}`sq_ours_stacked` of the stacked boxes; against the
# network trained on simulated and real segments on the same split: {glue:md}`v8_sq_ours`.
# A fit to the object's points as a whole does not see the segmentation's step 2 join a
# box's faces or a tin's lid with its side, which is where the proposed method loses
# most on these recordings. Read the stacked boxes' rates with the *found whole* column
# beside them: a stack that the split keeps as one object is still box-shaped, so both of
# its boxes, matched to that one estimate, count as named right when the estimate is
# called a hexahedron.
#
# **Of the paper's claims, then.** Figure 7's, the network ahead of RANSAC on surface
# primitives: with chapter 3's simulated training, {glue:md}`v7_sim`; with simulated and
# real segments in training, {glue:md}`v7_both`: a lead of {glue:md}`gap7_both` where
# the paper reports {glue:md}`paper7_gap`. Our RANSAC is far stronger on these recordings than the paper's
# ({glue:md}`r7_ransac` against {glue:md}`paper7_ransac`). Figure 8's, the proposed method
# ahead of end-to-end 3D ShapeNets on object primitives, with simulated and real
# segments in training: {glue:md}`v8_both`. That learning from real segments matters, which is what the
# paper did, holds: it moves the proposed method by {glue:md}`gain7` on surfaces and
# {glue:md}`gain8` on objects. We think most of the rest of the gap to the paper lies in
# the segmentation, which on these recordings joins faces that it keeps apart on
# simulated scans (step 2) and joins objects that touch (the object split), and in the
# sensor, a first-generation Kinect, coarser than the paper's Kinect V2. Step 2's angle
# chosen again on the learn split (above) moves the simulated network by
# {glue:md}`gain8_step2` on objects, where real segments in training moved it by
# {glue:md}`gain8`. All four changes together (the convexity split, step 2's angle and the
# desk's band from the learn split, real segments in training), what `repro approximate`
# runs on recordings, name {glue:md}`r8_rec` of the objects right: still below the paper's
# {glue:md}`paper8_proposed`, and on surfaces {glue:md}`r7_rec` against its
# {glue:md}`paper7_proposed`. Training chapter 3's network on simulated scans of the first
# Kinect instead of the Kinect V2 did not help: scored on the learn split
# (`scripts/first_kinect_training.py` prints the counts), it names fewer real segments
# right than the Kinect V2 training, most box faces becoming cylindrical surfaces; our
# first-Kinect model is noisier on flat faces than the real sensor (the table above), so
# it was not pursued.
