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
# # Beyond the paper: everyday objects

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_scenes = 15            # everyday-object scenes per size (10 objects each)
scales = [1.0, 1.5]      # mesh sizes: real, and scaled up into the paper's size range
n_train_scenes = 150     # the networks of chapters 3 and 6 (loaded from the cache)
n_val_scenes = 60
epochs = 5
n_curvature_scenes = 150 # training scenes the curvature baseline learns its class centres from
n_superquadric_scenes = 30  # chapter 6's training scenes the superquadric peer's threshold is learnt on
n_rounded_scenes = 40    # training scenes of boxes and cylinders with rounded edges (beyond the paper)
n_check_scenes = 30      # chapter 6's test scenes the network trained with them is also scored on
n_grasp_trials = 20      # grasp trials per YCB mesh (nine meshes) and grasp setting (two)
n_sweep_dev = 20         # development trials per primitive that chose the closing-sweep check
small_sizes = [[0.04, 0.04, 0.04], [0.08, 0.08, 0.06]]   # their size range (metres)
n_points_dev = 20        # development trials per development shape and setting (grasps from the points)
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_scenes": 1,
        "scales": [1.0],
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
        "n_curvature_scenes": 4,
        "n_superquadric_scenes": 2,
        "n_rounded_scenes": 2,
        "n_check_scenes": 1,
        "n_grasp_trials": 1,
        "n_sweep_dev": 1,
        "n_points_dev": 1,
    },
}

# %% [markdown]
# Every scene so far held exact primitives: flat boxes, perfect cylinders and spheres.
# The paper's test objects were real ones, recorded with a Kinect V2 (Sec. 4.1), and the
# objects people will point this method at are real too: boxes with bevelled edges and
# bulging faces, cans with rims and lids. This chapter asks how the method and its
# baselines cope with such shapes **without retraining anything**; a section beyond the
# paper then asks what simulated training shapes with rounded edges change.
#
# **Data.** Five meshes of scanned real objects from the YCB object set (Calli et al.
# 2015, CC BY 4.0; files and attribution in `data/ycb/`): the cracker box, the foam
# brick and the potted-meat can, scored as hexahedra, and the tomato-soup can and the
# chips can, scored as cylinders (the chips can is shipped as its convex hull alone, a
# 37-sided prism, which stands in for its visual mesh). The set's mustard bottle,
# banana, power drill and strawberry are left out of these scenes: no primitive fits
# them, so there is no right answer to score; they come back in the grasping section at
# the end. The set has no ball, so there are no spheres here.
# `repro.everyday` places ten of them on the desk as the simulated scenes place
# primitives (no contact, no occlusion, all in view; half of them lying on a side), with
# the same camera, desk and Kinect V2 noise model, and casts the rays with Open3D's
# `RaycastingScene`. At their real sizes the brick (5 × 7.5 × 5 cm) and the soup can
# (6.8 cm across) are **smaller than anything in training** (the paper's 10 × 5 × 10 to
# 25 × 17 × 31 cm), so every scene set is drawn twice: with the real sizes and with every
# mesh scaled by 1.5, which puts the small ones near or inside the paper's range (the
# cracker box and the 24 cm chips can then above it). Real shapes at real sizes, and real shapes at the sizes
# the network was trained on, tell the two effects apart.
#
# **Ground truth.** Each mesh is turned into its own frame (centred, its side faces
# along the axes); a triangle whose normal lies within 25° of an axis direction is a face
# of the box (a rectangle), or for the can the top or bottom (a disk) or the side (a
# cylindrical surface, normal within 25° of perpendicular to the axis). The triangles in
# between (rounded edges, rims) get no surface primitive: a segment made mostly of them
# is not scored, as segments without ground truth are not scored in chapter 6.
#
# **Methods and scoring** are those of chapter 6, unchanged: the chapter-3 network,
# our RANSAC and CGAL's Efficient RANSAC on every segment; the proposed fusion, the
# curvature method, end-to-end 3D ShapeNets and CGAL on every object. These scenes were
# used for nothing else: not for training, not for choosing a threshold (one development
# step of the last section looked at them; it says so there).

# %% tags=["hide-input"]
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from IPython.display import display

from repro import network, paper, paths, plots, plots_grasping, prose
from repro.approximation_experiment import (CGAL_METHOD, SUPERQUADRIC_METHOD, object_predictions,
                                            object_success_table, paired_comparison, proposed_labels,
                                            proposed_object_labels, proposed_scores, success_table,
                                            surface_predictions)
from repro.baselines import curvature, end_to_end, superquadric
from repro.data.rounded import RoundedConfig, train_with_rounded
from repro.data.scans import load_or_simulate
from repro.data.seeds import test_seeds, train_seeds
from repro.data.segments import DataConfig
from repro.everyday import YCB_OBJECTS, EverydayConfig, simulate_everyday
from repro.progress import bar
from repro.fusion import majority
from repro.segmentation import segment
from repro.training import train_or_load

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
data = DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes)
net, _, _ = train_or_load(data, network.TrainConfig(epochs=epochs))
e2e, _, _ = end_to_end.train_or_load(data, network.TrainConfig(epochs=epochs))
curv = curvature.fit(*curvature.training_features_cached(train_seeds(n_curvature_scenes)))
sq_threshold = superquadric.threshold_from_scenes(train_seeds(n_superquadric_scenes), progress=False)   # chapter 6's
net_rounded = train_with_rounded(data, network.TrainConfig(epochs=epochs), RoundedConfig(n_scenes=n_rounded_scenes),
                                 progress=False)         # beyond the paper: chapter 3's segments and rounded shapes'
sets = {}
for scale in scales:
    cfg = EverydayConfig(scale=scale)
    sets[scale] = [simulate_everyday(s, cfg) for s in bar(range(n_scenes), desc=f"everyday scenes x{scale}",
                                                        mininterval=5.0)]
display(prose.table(pd.DataFrame({f"size ×{x:g}": pd.Series([o["mesh"] for s in scans for o in s.meta["objects"]])
                                  .value_counts() for x, scans in sets.items()})
                    .rename(index=lambda m: m.removeprefix("Ycb")).rename_axis("YCB object"),
                    name="tab-everyday-counts", caption=(
    "How many copies of each YCB object the everyday scenes hold, per size (×1: the object's "
    "real size; other columns: the meshes scaled by that factor).")))

# %% [markdown]
# The first scene of each size (the placement draws differ, so they are not the same
# scene): the rendered view, the ground-truth surfaces (grey: object pixels without a
# surface primitive, the rounded edges and rims) and the segmentation.

# %% mystnb={"figure": {"caption": "The first everyday scene of each size, one a row: the rendered view of the YCB meshes on the desk; their ground-truth surface primitives (grey: object pixels with no primitive, such as rounded edges and rims); and the segments our segmentation finds (one colour each).", "name": "fig-everyday-scenes"}, "image": {"alt": "Rows of everyday-object scenes: rendered view, true surface primitives, found segments."}}
examples = [sets[x][0] for x in scales]
fig = plots_grasping.everyday_examples(examples, [segment(s) for s in examples])
fig.savefig(out / "everyday_examples.png", dpi=110)

# %% [markdown]
# ## Surfaces and objects
#
# The tables of Figures 7 and 8, on the segments and objects of the everyday scenes, at
# each size; then the object rates per mesh.

# %% tags=["hide-input"]
VOTE = "ours: vote of three (network, end-to-end, superquadric)"   # beyond the paper: chapter 9's majority
ROUNDED = "ours: network trained with rounded shapes"                # beyond the paper: repro.data.rounded
E2E = "end-to-end 3D ShapeNets"
VOTE_ROUNDED = "ours: vote of three, network trained with rounded shapes"
methods = ["curvature", CGAL_METHOD, SUPERQUADRIC_METHOD, "end-to-end 3D ShapeNets", "proposed", VOTE, ROUNDED,
           VOTE_ROUNDED]
surf_rows, obj_rows, mesh_rows, paired, obj_paired, vote_paired, rounded_paired = [], [], [], [], [], [], []
for scale, scans in sets.items():
    pred = surface_predictions(scans, net, progress=False)
    pred[ROUNDED] = proposed_labels(scans, net_rounded)
    t = success_table(pred, ["proposed", "RANSAC", CGAL_METHOD, ROUNDED], {}).drop(columns="paper_rate")
    surf_rows.append(t.assign(scale=scale))
    paired += [dict(paired_comparison(pred, "proposed", m), scale=scale) for m in ("RANSAC", CGAL_METHOD)]
    objects = object_predictions(scans, net, e2e, curv, progress=False, superquadric_threshold=sq_threshold)
    objects[VOTE] = [majority(p, e, q) for p, e, q in
                     zip(objects["proposed"], objects["end-to-end 3D ShapeNets"], objects[SUPERQUADRIC_METHOD])]
    objects[ROUNDED] = proposed_object_labels(scans, net_rounded)
    objects[VOTE_ROUNDED] = [majority(p, e, q) for p, e, q in
                             zip(objects[ROUNDED], objects["end-to-end 3D ShapeNets"], objects[SUPERQUADRIC_METHOD])]
    vote_paired.append(dict(paired_comparison(objects, VOTE, "proposed"), scale=scale))
    rounded_paired += [dict(paired_comparison(pred, ROUNDED, "proposed"), scale=scale, of="segments",
                            first=ROUNDED, second="proposed")]
    rounded_paired += [dict(paired_comparison(objects, a, b), scale=scale, of="objects", first=a, second=b)
                       for a, b in ((ROUNDED, "proposed"), (VOTE_ROUNDED, "proposed"), (ROUNDED, E2E),
                                    (VOTE_ROUNDED, E2E))]
    obj_paired.append(dict(paired_comparison(objects, "proposed", "end-to-end 3D ShapeNets"), scale=scale))
    t = object_success_table(objects, methods, {}).drop(columns="paper_rate")
    obj_rows.append(t.assign(scale=scale))
    objects["mesh"] = [o["mesh"] for s in scans for o in s.meta["objects"]]
    mesh_rows += [{"scale": scale, "mesh": m, "primitive": YCB_OBJECTS[m].label, "n": len(g),
                   **{f"{k} rate": float((g[k] == g.truth).mean()) for k in methods}}
                  for m, g in objects.groupby("mesh")]
first = ["scale", "method", "n", "successes", "rate", "ci_low", "ci_high"]
surf = pd.concat(surf_rows, ignore_index=True)
surf = surf[first + [c for c in surf.columns if c not in first]]
objs = pd.concat(obj_rows, ignore_index=True)
objs = objs[first + [c for c in objs.columns if c not in first]].dropna(axis=1, how="all")
by_mesh = pd.DataFrame(mesh_rows)
# Saved like fig7.csv / fig8.csv: the overall rates (the prose quotes a per-class rate; they
# are not saved). CGAL's per-mesh rates are left out of the saved table: its generator is seeded
# from the clock, and on 20-30 objects a mesh they move by 10 points between runs.
surf[first].to_csv(out / "everyday_surfaces.csv", index=False)
objs[first].to_csv(out / "everyday_objects.csv", index=False)
by_mesh.drop(columns=f"{CGAL_METHOD} rate").to_csv(out / "everyday_by_object.csv", index=False)
display(prose.table(prose.rate_table(surf.assign(scale=surf.scale.map(lambda x: f"size ×{x:g}")), columns="scale"),
                    name="tab-everyday-surfaces", caption=(
    "Surface primitives on the segments of the everyday scenes (as Figure 7): the share of "
    "segments whose surface primitive each method names right, one column per size, with its "
    "95 % Wilson interval in brackets.")))
display(prose.table(prose.tidy(pd.DataFrame(paired).assign(scale=lambda d: d.scale.map(lambda x: f"×{x:g}"))
                               .rename(columns={"items": "segments", "a_only": "only proposed right",
                                                "b_only": "only the other right", "p_value": "p (exact McNemar)"})
                               .set_index(["methods", "scale"])), name="tab-everyday-paired", caption=(
    "The proposed method against each baseline on the same everyday segments, per size: how "
    "many segments only one of the two names right, and the two-sided p-value of the exact "
    "McNemar test on those.")))
display(prose.table(prose.rate_table(objs.assign(scale=objs.scale.map(lambda x: f"size ×{x:g}")), columns="scale"),
                    name="tab-everyday-objects", caption=(
    "Object primitives of the everyday objects (as Figure 8): the share each method names "
    "right, one column per size, with its 95 % Wilson interval in brackets.")))
rate_columns = [c for c in by_mesh.columns if c.endswith(" rate")]
display(prose.table(by_mesh.assign(scale=by_mesh.scale.map(lambda x: f"×{x:g}"),
                                   mesh=by_mesh.mesh.str.removeprefix("Ycb"),
                                   **{c: by_mesh[c].map(lambda v: prose.pct(v, 0)) for c in rate_columns})
                    .rename(columns={"mesh": "object"}).set_index(["object", "primitive", "scale"])
                    .rename(columns=lambda c: c.removesuffix(" rate")), name="tab-everyday-by-mesh", caption=(
    "The object primitive per YCB object and size: *primitive*, the one a person would give it; "
    "*n*, the copies in the scenes; then the share of them each method names right.")))

# %% [markdown]
# Beside the primitive test scenes of chapter 6 (the tables that chapter wrote in this
# run, or the committed ones when this notebook runs alone):

# %% tags=["hide-input"]
fig7, fig8 = (pd.read_csv(out / f if (out / f).is_file() else paths.results_dir() / f) for f in ("fig7.csv", "fig8.csv"))
figures = {}
for name, ref, ours in (("surfaces", fig7, surf), ("objects", fig8, objs)):
    tables = {"primitive test scenes (chapter 6)": ref}
    tables.update({f"everyday objects, size x{x}": ours[ours.scale == x] for x in scales})
    figures[name] = tables

P7, P8 = "proposed (3D ShapeNets surfaces)", "proposed (surfaces + fusion)"
cell = lambda t, scale, method, col="rate": float(t[(t.scale == scale) & (t.method == method)][col].iloc[0])  # noqa: E731
both = lambda t, method, col="rate": " / ".join(prose.pct(cell(t, x, method, col)) for x in scales)  # noqa: E731
pair = pd.DataFrame(paired)
vs_ransac = pair[pair.methods == "proposed vs RANSAC"].set_index("scale")
vs_e2e = pd.DataFrame(obj_paired).set_index("scale")
meshes = by_mesh.set_index(["scale", "mesh"])
per_mesh = lambda m, col="proposed rate": " / ".join(prose.pct(meshes[col].get((x, m), float("nan")))  # noqa: E731
                                                     for x in scales)
sizes = " and ".join(f"×{x:g}" for x in scales)
prose.glue(
    ev_sizes=sizes, ev_scenes=prose.num(n_scenes), ev_objects=prose.num(cell(objs, scales[0], P8, "n")),
    ev_segments=prose.num(cell(surf, scales[0], P7, "n")),
    ev_ch6_proposed=prose.pct(fig7.rate[fig7.method == P7].iloc[0]),
    ev_ch6_ransac=prose.pct(fig7.rate[fig7.method == "RANSAC"].iloc[0]),
    ev_ch6_gap=prose.points(fig7.rate[fig7.method == P7].iloc[0] - fig7.rate[fig7.method == "RANSAC"].iloc[0]),
    ev_surf_proposed=both(surf, P7), ev_surf_ransac=both(surf, "RANSAC"), ev_surf_cgal=both(surf, CGAL_METHOD),
    ev_gap=" / ".join(prose.points(cell(surf, x, P7) - cell(surf, x, "RANSAC")) for x in scales),
    ev_ransac_disk=both(surf, "RANSAC", "rate_disk"),
    ev_obj_e2e=both(objs, E2E), ev_obj_proposed=both(objs, P8), ev_obj_curv=both(objs, "curvature"),
    ev_paper_gap=prose.points(paper.FIG7_SURFACE_PRIMITIVE["proposed"] - paper.FIG7_SURFACE_PRIMITIVE["RANSAC"]),
    ev_surf_verdict=prose.paired_verdict(vs_ransac, scales, "the network", "RANSAC"),
    ev_obj_verdict=prose.paired_verdict(vs_e2e, scales, "the proposed method", "the end-to-end network"),
    ev_obj_sq=both(objs, SUPERQUADRIC_METHOD), ev_obj_vote=both(objs, VOTE), ev_sq_threshold=prose.num(sq_threshold, 2),
    ev_vote_verdict=prose.paired_verdict(pd.DataFrame(vote_paired).set_index("scale"), scales, "the vote",
                                         "the proposed method"),
    ev_sq_meat=per_mesh("YcbPottedMeatCan", f"{SUPERQUADRIC_METHOD} rate"),
    ev_vote_meat=per_mesh("YcbPottedMeatCan", f"{VOTE} rate"),
    ev_vote_chips=per_mesh("YcbChipsCan", f"{VOTE} rate"),
    ev_vote_e2e=" / ".join(f"{prose.points(abs(d))} {'above' if d >= 0 else 'below'}"
                           for d in (cell(objs, x, VOTE) - cell(objs, x, E2E) for x in scales)),
    ev_gap_direction=("towards the paper's" if min(cell(surf, x, P7) - cell(surf, x, "RANSAC") for x in scales)
                      > float(fig7.rate[fig7.method == P7].iloc[0] - fig7.rate[fig7.method == "RANSAC"].iloc[0])
                      else "not consistently towards the paper's"),
    ev_meat=per_mesh("YcbPottedMeatCan"),
    ev_e2e_chips=per_mesh("YcbChipsCan", "end-to-end 3D ShapeNets rate"),
    ev_e2e_meat=per_mesh("YcbPottedMeatCan", "end-to-end 3D ShapeNets rate"),
    ev_chips=per_mesh("YcbChipsCan"),
    ev_halfwidth=prose.points(((surf.ci_high - surf.ci_low) / 2).median()),
    ev_scale_gains=", ".join(f"{m.split(' (')[0]} {prose.points(cell(objs, scales[-1], m) - cell(objs, scales[0], m))}"
                             for m in dict.fromkeys(objs.method)) if len(scales) > 1 else "one size only in this run")

# %% mystnb={"figure": {"caption": "Figure 7's measure on everyday objects: the share of segments whose surface primitive each method names right, on chapter 6's exact primitives (first bar of each group) and on the YCB meshes at each size. Error bars: 95 % Wilson intervals.", "name": "fig-everyday-surfaces"}, "image": {"alt": "Grouped bar chart of surface-primitive success per method, primitives against everyday objects."}}
fig = plots_grasping.rates_side_by_side(figures["surfaces"], "Surfaces: exact primitives against everyday objects")
fig.savefig(out / "everyday_surfaces.png", dpi=120)

# %% mystnb={"figure": {"caption": "Figure 8's measure on everyday objects: the share of objects whose object primitive each method names right, on chapter 6's exact primitives and on the YCB meshes at each size. Error bars: 95 % Wilson intervals.", "name": "fig-everyday-objects"}, "image": {"alt": "Grouped bar chart of object-primitive success per method, primitives against everyday objects."}}
fig = plots_grasping.rates_side_by_side(figures["objects"], "Objects: exact primitives against everyday objects")
fig.savefig(out / "everyday_objects.png", dpi=120)

# %% [markdown]
# ## What this shows
#
# {glue:md}`ev_scenes` scenes per size ({glue:md}`ev_sizes`), {glue:md}`ev_objects`
# objects and {glue:md}`ev_segments` scored segments at the real size, so a rate's 95 %
# interval spans about ±{glue:md}`ev_halfwidth`. Runs whose networks differ in the last digits (another
# CPU, or bfloat16 training; see Reproducibility) move these rates by a point or two and
# a mesh's by two items: differences of that size here say nothing about the method.
# Rates below are given as real size / 1.5 times.
#
# * **Surfaces: real shapes cost every method.** On exact primitives (chapter 6) the
#   network names {glue:md}`ev_ch6_proposed` of the segments right and our RANSAC
#   {glue:md}`ev_ch6_ransac`; on the everyday meshes the network gets
#   **{glue:md}`ev_surf_proposed`**, RANSAC **{glue:md}`ev_surf_ransac`**. The paired
#   counts (the second table: where one method is right and the other wrong) are
#   {glue:md}`ev_surf_verdict`. RANSAC loses most on the cans' tops and bottoms (its disk
#   rate: {glue:md}`ev_ransac_disk`): a real lid has a rim and a raised edge, and RANSAC
#   then explains it better by a sphere or a cylinder, or its outline test misreads the
#   rim. CGAL's Efficient RANSAC drops further ({glue:md}`ev_surf_cgal`; its rows move by
#   a few points between runs, as in chapter 6).
# * **The gap to RANSAC is nowhere near the paper's.** {glue:md}`ev_gap` here, against
#   {glue:md}`ev_ch6_gap` on the exact primitives and {glue:md}`ev_paper_gap` in the paper, so real
#   shapes move the comparison {glue:md}`ev_gap_direction` direction, and by far less
#   than its size. The paper's real recordings differ from these scenes in more than
#   shape (sensor artefacts, materials, clutter on a real desk); the real mOSD recordings
#   of chapter 2 have object labels but no shape labels, so they cannot tell which of
#   these matters yet.
# * **Objects: the proposed method and the end-to-end network are close.** End-to-end
#   3D ShapeNets names {glue:md}`ev_obj_e2e` of the objects right, the proposed fusion
#   {glue:md}`ev_obj_proposed`; paired, {glue:md}`ev_obj_verdict`. They miss different
#   objects (the per-mesh table). The proposed method's weakest object is the
#   potted-meat can ({glue:md}`ev_meat` right): its short sides are strongly rounded,
#   the network calls those patches cylindrical surfaces, and the fusion sums them into
#   a cylinder; the end-to-end network, which sees the whole object and its box-like
#   outline, names it right in {glue:md}`ev_e2e_meat`. The end-to-end network's weak object is the chips can
#   ({glue:md}`ev_e2e_chips` right, the proposed method {glue:md}`ev_chips`), a can
#   longer and more faceted (a 37-sided hull) than any other here. The set is small (five
#   meshes), so we read this as a warning about rounded boxes for the proposed method
#   and about long cans for the end-to-end one rather than as a verdict.
# * **A vote of three (beyond the paper).** Chapter 9's majority, unchanged: the proposed
#   method, end-to-end 3D ShapeNets and the superquadric peer (its round-exponent
#   threshold, {glue:md}`ev_sq_threshold`, learnt on chapter 6's simulated training
#   scenes, never on these meshes) each name a primitive; the one two of them name wins,
#   and where all three differ the proposed method's answer stands. The superquadric
#   alone names {glue:md}`ev_obj_sq` of the objects right, the vote {glue:md}`ev_obj_vote`
#   ({glue:md}`ev_vote_e2e` end-to-end 3D ShapeNets); paired against the proposed
#   method, {glue:md}`ev_vote_verdict`. On the chips can, the end-to-end network's weak
#   object, the vote names {glue:md}`ev_vote_chips` right. The rounded box is another
#   matter: the superquadric reads the potted-meat can's rounded sides as round too
#   ({glue:md}`ev_sq_meat` right), so it cannot outvote the proposed method's mistakes
#   there, and the vote names the can right in {glue:md}`ev_vote_meat`. The vote only
#   names the primitive; the sizes and grasps below are the proposed method's.
# * **The curvature method collapses** ({glue:md}`ev_obj_curv`): its class centres were
#   learnt on the exact primitives of the training scenes, 10 to 31 cm across, and the
#   small everyday objects, with their creases and bevels, are more curved than any
#   training box or cylinder of their kind (it has no notion of size apart from
#   curvature). Scaling the meshes up into the trained size range helps it
#   most ({glue:md}`ev_scale_gains`, objects right at ×1.5 minus ×1).

# %% [markdown]
# ## Beyond the paper: rounded shapes in training
#
# The failures above have one cause in common, and it lies in the training data, not in
# the method: the simulated training scenes hold only exact primitives, so the network
# has never seen a box edge that turns smoothly, a can whose rim is rounded, or objects
# as small as the brick and the soup can. Where two faces of the potted-meat can meet
# in a rounded edge, step 1 grows one segment over both, and a bent segment looks, to a
# network that knows only sharp boxes, like a cylinder's side. `repro.data.rounded`
# adds what was missing, without touching the YCB meshes: {glue:md}`rd_scenes`
# simulated desk scenes (their own seeds) of boxes and cylinders drawn from
# {glue:md}`rd_sizes` with their edges and rims rounded by {glue:md}`rd_radius`
# (procedural meshes, ray-cast and labelled as this chapter labels the YCB meshes: a
# face's triangles are rectangles, a can's top a disk and its side a cylindrical
# surface, the rounded bands in between nothing). Their {glue:md}`rd_segments` labelled
# step-2 segments join chapter 3's {glue:md}`rd_sim_segments`, and a network is trained
# on both with chapter 3's recipe (validation accuracy {glue:md}`rd_val`). The
# paper's method keeps its rows; this network's are named *ours: network trained with
# rounded shapes*, and the vote of three with it in place of chapter 3's network
# *ours: vote of three, network trained with rounded shapes*.
#
# One step of how this came about must be told, because it touches the test meshes. A
# first version held rounded boxes only; scored on these scenes, it mended the
# potted-meat can but named many of the chips cans boxes. The cylinders with rounded
# rims were added after we had seen that, and nothing else was changed (the sizes, radii and number of scenes were those of the first version). The
# YCB rows of this network are therefore not as untouched by development as the
# method's own; chapter 6's primitive test scenes, below, are a check it was not
# developed on.

# %% tags=["hide-input"]
check_scans = list(load_or_simulate(test_seeds(n_check_scenes), progress=False))
rounded_check = pd.DataFrame([
    {"network": "chapter 3 (the paper's method)", **proposed_scores(check_scans, net)},
    {"network": ROUNDED, **proposed_scores(check_scans, net_rounded)}])
rounded_check.to_csv(out / "everyday_rounded_check.csv", index=False)
display(prose.table(prose.tidy(rounded_check.assign(surface_rate=rounded_check.surface_rate.map(prose.pct),
                                                    object_rate=rounded_check.object_rate.map(prose.pct))
                               .rename(columns={"surface_rate": "surfaces right", "object_rate": "objects right"})
                               .set_index("network")), name="tab-everyday-rounded-check", caption=(
    "The network trained with rounded shapes on chapter 6's primitive test scenes (exact boxes, "
    "cylinders and spheres; the paper's test set), beside chapter 3's network: the proposed "
    "method's surface and object primitives with each.")))
rp = pd.DataFrame(rounded_paired)
short_r = {ROUNDED: "rounded-shape network", VOTE_ROUNDED: "its vote of three", "proposed": "chapter 3's network",
           E2E: "end-to-end 3D ShapeNets"}
rp_view = rp.assign(pair=rp["first"].map(short_r) + " vs " + rp["second"].map(short_r),
                    scale=rp.scale.map(lambda x: f"size ×{x:g}"),
                    cell=[f"{a} to {b} (p = {p:.3f})" for a, b, p in zip(rp.a_only, rp.b_only, rp.p_value)])
rp_view = rp_view.pivot(index=["pair", "of"], columns="scale", values="cell").reindex(
    pd.MultiIndex.from_frame(rp_view[["pair", "of"]].drop_duplicates())).rename_axis(["methods", "on"])
display(prose.table(rp_view.rename_axis(columns=None), name="tab-everyday-rounded-paired", caption=(
    "The network trained with rounded shapes (the proposed method with it), and the vote of three "
    "with it, against chapter 3's network and end-to-end 3D ShapeNets on the same everyday segments "
    "and objects, per size: how many only the first names right to how many only the second, and "
    "the two-sided p-value of the exact McNemar test on those.")))
rcfg = RoundedConfig(n_scenes=n_rounded_scenes)
pick = lambda a, b, of: rp[(rp.methods == f"{a} vs {b}") & (rp.of == of)].set_index("scale")  # noqa: E731
check_at = rounded_check.set_index("network")
prose.glue(
    rd_scenes=prose.num(n_rounded_scenes),
    rd_sizes=" to ".join(" × ".join(f"{100 * x:g}" for x in e) + " cm" for e in (rcfg.size_min, rcfg.size_max)),
    rd_radius=" to ".join(f"{1000 * x:g}" for x in rcfg.radius) + " mm",
    rd_segments=prose.num(net_rounded.meta["n_rounded_segments"]),
    rd_sim_segments=prose.num(net_rounded.meta["n_train_segments"] - net_rounded.meta["n_rounded_segments"]),
    rd_val=prose.pct(net_rounded.meta["history"][-1]["val_accuracy"]),
    rd_surf=both(surf, ROUNDED), rd_obj=both(objs, ROUNDED), rd_vote=both(objs, VOTE_ROUNDED),
    rd_meat=per_mesh("YcbPottedMeatCan", f"{ROUNDED} rate"), rd_chips=per_mesh("YcbChipsCan", f"{ROUNDED} rate"),
    rd_brick=per_mesh("YcbFoamBrick", f"{ROUNDED} rate"), rd_soup=per_mesh("YcbTomatoSoupCan", f"{ROUNDED} rate"),
    rd_vs_proposed=prose.paired_verdict(pick(ROUNDED, "proposed", "objects"), scales, "the network trained with "
                                        "rounded shapes", "chapter 3's"),
    rd_vs_e2e=prose.paired_verdict(pick(ROUNDED, E2E, "objects"), scales, "it", "the end-to-end network"),
    rd_vote_vs_e2e=prose.paired_verdict(pick(VOTE_ROUNDED, E2E, "objects"), scales, "the vote with it",
                                        "the end-to-end network"),
    rd_surf_vs=prose.paired_verdict(pick(ROUNDED, "proposed", "segments"), scales, "it", "chapter 3's network"),
    rd_check_surf=" against ".join(prose.pct(check_at.surface_rate[k]) for k in (ROUNDED, check_at.index[0])),
    rd_check_obj=" against ".join(prose.pct(check_at.object_rate[k]) for k in (ROUNDED, check_at.index[0])),
    rd_check_n=prose.num(int(check_at.objects.iloc[0])),
    rd_check_verdict=("what it learnt about rounded shapes cost the exact ones at most a point"
                      if (check_at.iloc[0] - check_at.loc[ROUNDED])[["surface_rate", "object_rate"]].max() <= 0.01
                      else "what it learnt about rounded shapes cost the exact ones " + " and ".join(
                          f"{prose.points(check_at.iloc[0][c] - check_at.loc[ROUNDED][c])} of the {w}"
                          for c, w in (("surface_rate", "segments"), ("object_rate", "objects")))))

# %% [markdown]
# With the rounded shapes in training, the network names **{glue:md}`rd_surf`** of the
# everyday segments right (chapter 3's: {glue:md}`ev_surf_proposed`; paired,
# {glue:md}`rd_surf_vs`) and the proposed
# method **{glue:md}`rd_obj`** of the objects (chapter 3's network:
# {glue:md}`ev_obj_proposed`; paired, {glue:md}`rd_vs_proposed`). Against end-to-end
# 3D ShapeNets, {glue:md}`rd_vs_e2e`. The potted-meat can, the proposed method's weak
# object, is now named right in {glue:md}`rd_meat` of its views; the chips can in
# {glue:md}`rd_chips`, the foam brick in {glue:md}`rd_brick` and the soup can in
# {glue:md}`rd_soup`. The vote of three with this network names {glue:md}`rd_vote` right
# ({glue:md}`rd_vote_vs_e2e`). On chapter 6's primitive test scenes
# ({glue:md}`rd_check_n` objects), where the paper's training set is at home, it names
# {glue:md}`rd_check_surf` of the segments and {glue:md}`rd_check_obj` of the objects
# right, so {glue:md}`rd_check_verdict`. The grasps below still run on chapter 3's
# network, as the paper's method does.
#
# ## Grasping them
#
# The last step of the method is the grasp. Chapter 7's experiment, unchanged (the same
# JACO2, SR300-like sensor, grasp rules, planner, lift and success test), now with one
# YCB mesh on the desk per trial instead of a primitive: its convex decomposition
# (V-HACD, shipped with the YCB files) collides, its visual mesh is what the sensor
# sees. Each of the five scored meshes and the four that no primitive fits — the
# **mustard bottle**, the **banana**, the **power drill** and the nearly round
# **strawberry**, for which any primitive whose grasp lifts them counts — is grasped in
# {glue:md}`gr_trials` seeded trials (seeds 2000 on): real size, random yaw, lying on a
# side half of the time, settled under physics for a second before the scan. Mass
# (200 g) and friction are chapter 7's, so the comparison isolates the shapes. No draw
# is rejected, although the drill's grip and the bottle's body are close to the hand's
# 12 cm opening or beyond it. The success test takes the object's lowest point from the
# mesh's own vertices in its pose after the hold. Earlier runs of this book took it from
# pybullet's bounding box of the convex decomposition. That box lay up to 3 cm below a
# resting mesh, so many lifted chips cans, bricks and drills, held 11 to 13 cm up, were
# counted as slipped.
#
# **Four additions of ours.** The paper's rules take the grasps from the fitted primitive
# alone, so a wrong primitive, or one wider than the hand, leaves the robot nothing to
# try; a low object is gripped so deep that the closing fingertips meet the desk; the
# curved side of a lying can is approached from the sensor's side, so that the hand
# closes along a line tilted towards the desk; and an object that no primitive fits may
# offer no grasp of its primitive, nor of its box, that the arm can execute, though a part
# of it would fit the hand.
#
# * The **box fallback** keeps the object primitive the method names (it is what the
#   tables score) but, where none of its grasps fits the opening, grasps the object as
#   the box fitted to its points instead (the hexahedron fit of chapter 4, with the rules
#   of chapter 5). It has no parameter; its idea came from the bottle's failures in an
#   earlier run of this chapter, so these meshes are not a clean test of it. It changes
#   only a trial whose every grasp is wider than the hand; of chapter 7's
#   {glue:md}`gr_ch7_n` Figure 11 trials, {glue:md}`gr_ch7_wide` ended that way.
# * The **closing-sweep check** closes the fingers kinematically at the grasp pose before
#   the grasp is executed; where they would come within 3 mm of the desk, the hand grasps
#   that much higher up, at most 1 cm above the surface it grasps (the long fingertips
#   still reach down past the top of a low object), or gives the candidate up. It was
#   chosen on small simulated primitives (development seeds, below), not on these meshes;
#   the 1 cm was added in a later run, on a development shape (the second table below),
#   after the banana's grasps had all been given up in the run before.
# * **Lying cylinders from above**: the paper's position rule puts the grasp of a
#   cylinder's curved side where its visible points are; for a cylinder lying on the
#   desk, seen obliquely, that approach is tilted, the fingers close across the can along
#   a line slanting down to the desk, and the lower fingertip meets the desk before the
#   hand closes (the sweep check then gives the candidate up). We approach the curved
#   side of a *lying* cylinder straight from above instead, closing parallel to the
#   desk; a standing cylinder, a box and a sphere keep the paper's grasps. It has no
#   parameter. Its idea came from the lying soup and chips cans of an earlier run of this
#   chapter, so for these two meshes it is not a clean test; it was checked on small
#   simulated cylinders (the table below) before it was run on the meshes.
# * **Grasps from the points**: after the grasps of the fitted primitive, the hand may try
#   those of the box fitted to the object's points, and then grasps straight from above
#   across a narrow slab of the points themselves: for closing directions 5° apart, the
#   points are cut into 3 cm slabs (the finger pads) across it; a slab whose points span
#   no more than the opening, and whose two ends are faces square to the closing direction
#   (not a corner), can be gripped between the fingers; the slabs nearest the object's
#   centre and narrowest come first. These candidates are tried only where no grasp before
#   them can be executed, so a trial that the other additions lift is the same trial. Its
#   idea came from the power drill and the banana of the last run (so for them it is not a
#   clean test); it was developed on two objects made of boxes, a block with a grip and a
#   foot too long for the hand whichever way its box is taken, and a low bent bar (the
#   second table below), never on these meshes.
#
# "Ours" below is the paper's method with all four. The same trials (seeds, poses, scans)
# run with the paper's rules and with ours; a trial that no addition touches is the same
# trial in both.

# %% tags=["hide-input"]
from repro.everyday import GRASP_OBJECTS
from repro.sim import experiment as grasp_experiment
from repro.sim.settings import TrialConfig

small = dict(size_min=tuple(small_sizes[0]), size_max=tuple(small_sizes[1]))
DEV_SETTINGS = {"the paper's grasp depth": {},
                "with the closing-sweep check": {"sweep_check": True},
                "sweep check, lying cylinders from above": {"sweep_check": True, "lying_from_above": True}}
sweep_dev = pd.concat([grasp_experiment.run_setting(name, n_sweep_dev, net, TrialConfig(**small, **extra),
                                                    seed0=0, progress=False)[0]
                       for name, extra in DEV_SETTINGS.items()], ignore_index=True)
sweep_dev.to_csv(out / "everyday_sweep_development.csv", index=False)
display(prose.table(prose.rate_table(sweep_dev, index="setting", columns="primitive"), name="tab-sweep-development",
                    caption=(
    f"Choosing the closing-sweep check on simulated primitives smaller than the paper's range "
    f"({' × '.join(f'{100 * x:g}' for x in small_sizes[0])} to "
    f"{' × '.join(f'{100 * x:g}' for x in small_sizes[1])} cm), development seeds 0-{n_sweep_dev - 1} "
    f"per primitive: the share of trials lifted and held (95 % Wilson interval in brackets), "
    f"without the check, with it, and with it and lying cylinders grasped from above (which "
    f"changes only a lying cylinder's side grasp: boxes and spheres are the same trials).")))

# %% tags=["hide-input"]
from repro.user_mesh import DEVELOPMENT_MESHES, development_mesh

dev_meshes = [development_mesh(k) for k in DEVELOPMENT_MESHES]
block, bar = DEVELOPMENT_MESHES["handled block"], DEVELOPMENT_MESHES["bent bar"]
three = dict(box_fallback=True, sweep_check=True, lying_from_above=True)
POINTS_DEV = {"three additions, as first chosen": {**three, "sweep_past_top": 0.0},
              "sweep check up to 1 cm past the top": three,
              "ours: also grasps from the points": {**three, "points_fallback": True}}
points_dev = pd.concat([grasp_experiment.mesh_grasp_table(grasp_experiment.run_experiment(
    n_points_dev, net, TrialConfig(**extra), seed0=0, objects=dev_meshes, progress=False, cache=False)[0])
    .assign(setting=name) for name, extra in POINTS_DEV.items()], ignore_index=True)
points_dev.insert(0, "shape", points_dev.pop("mesh").str.replace("_", " "))
points_dev.to_csv(out / "everyday_points_development.csv", index=False)
display(prose.table(prose.rate_table(points_dev, index="setting", columns="shape"), name="tab-points-development",
                    caption=(
    f"Developing the grasps from the points on two shapes made of boxes that no primitive fits "
    f"(development seeds 0-{n_points_dev - 1} per shape, at their own size, lying on a side half of "
    f"the time as the meshes below): the share of trials lifted and held (95 % Wilson interval in "
    f"brackets) with our first three additions as first chosen, with the sweep check allowed to "
    f"raise the hand up to 1 cm past the surface it grasps, and with the grasps from the points too. "
    f"*handled block*: a body {100 * block[0][0]:g} cm long with a grip {100 * block[1][0]:g} cm wide and a foot "
    f"under it, {100 * dev_meshes[0].extents.max():.0f} cm long in all; *bent bar*: three "
    f"{100 * bar[0][2]:g} cm bars at {bar[0][5]:g}° bends, {100 * dev_meshes[1].extents.max():.0f} cm long.")))

fig11, fig11_trials = (pd.read_csv(out / f if (out / f).is_file() else paths.results_dir() / f)
                       for f in ("fig11.csv", "grasp_trials.csv"))
settings_ = {"paper": TrialConfig(), "ours": TrialConfig(box_fallback=True, sweep_check=True, lying_from_above=True,
                                                     points_fallback=True)}
runs = {k: grasp_experiment.run_experiment(n_grasp_trials, net, c, objects=list(GRASP_OBJECTS),
                                           seed0=grasp_experiment.MESH_TRIAL_SEED_BASE)[0]
        for k, c in settings_.items()}
grasp_trials, fb_trials = runs["paper"], runs["ours"]
rounded_trials = grasp_experiment.run_experiment(n_grasp_trials, net_rounded, settings_["ours"],
                                                 objects=list(GRASP_OBJECTS),
                                                 seed0=grasp_experiment.MESH_TRIAL_SEED_BASE)[0]
grasps = grasp_experiment.mesh_grasp_table(grasp_trials, reference=fig11)
grasps_fb = grasp_experiment.mesh_grasp_table(fb_trials, reference=fig11)
grasps_rounded = grasp_experiment.mesh_grasp_table(rounded_trials, reference=fig11)
grasps_rounded.to_csv(out / "everyday_grasps_rounded.csv", index=False)
grasps.to_csv(out / "everyday_grasps.csv", index=False)
grasp_trials.to_csv(out / "everyday_grasp_trials.csv", index=False)
grasps_fb.to_csv(out / "everyday_grasps_ours.csv", index=False)
fb_trials.to_csv(out / "everyday_grasp_trials_ours.csv", index=False)


def shown(table, trials):
    t = grasp_experiment.setting_summary(table, trials, by="mesh")[["lifted", "rate (95 % interval)"]]
    t.insert(0, "primitive", table.set_index("mesh").primitive)
    t.insert(1, "seen as (H / C / S / none)", [
        " / ".join(str(int(r[f"predicted_{k}"])) for k in ("hexahedron", "cylinder", "sphere", "nothing"))
        for _, r in table.iterrows()])
    fails = grasp_experiment.failure_table(trials, by="mesh")
    t["failed trials"] = [", ".join(f"{f} {n}" for f, n in fails[m].items() if n) for m in t.index]
    return t.rename(index=lambda m: m.removeprefix("Ycb")).rename_axis("object")


display(prose.table(shown(grasps, grasp_trials), name="tab-everyday-grasps", caption=(
    "Grasp trials per YCB object at its real size, by the paper's rules: *primitive*, the one "
    "a person would give it (*any*: none fits, every grasp that lifts counts); *seen as*, in "
    "how many trials the method saw a hexahedron, a cylinder, a sphere or nothing; *lifted*, the trials in "
    "which the hand lifted the object and held it; *rate*, that share with its 95 % Wilson "
    "interval; *failed trials*, the others by the first thing that went wrong.")))
display(prose.table(shown(grasps_fb, fb_trials), name="tab-everyday-grasps-ours", caption=(
    "The same trials (seeds, poses, scans) with our four additions: the box fallback (where "
    "no grasp of the fitted primitive fits the hand, the box fitted to the object's points is "
    "grasped), the closing-sweep check, lying cylinders grasped from above and grasps from the "
    "points (tried where nothing before them can be executed). The columns as in the previous table.")))
display(prose.table(shown(grasps_rounded, rounded_trials), name="tab-everyday-grasps-rounded", caption=(
    "The same trials with our four additions and, in place of chapter 3's network, the network "
    "trained also with rounded shapes (the section above) as the method's surface classifier. "
    "The columns as in the first table.")))
fails = grasp_experiment.failure_table(grasp_trials, by="mesh")
fails_fb = grasp_experiment.failure_table(fb_trials, by="mesh")
g, gf, gr = grasps.set_index("mesh"), grasps_fb.set_index("mesh"), grasps_rounded.set_index("mesh")
reached = lambda t, ok: [m.removeprefix("Ycb") for m in GRASP_OBJECTS  # noqa: E731
                         if (t.rate[m] >= (0.8 if GRASP_OBJECTS[m] is not None else 0.6)) == ok]
lifted = lambda m, t=g: f"{int(t.successes[m])} of {int(t.trials[m])}"  # noqa: E731
both_lifted = lambda m: f"{lifted(m)} → {lifted(m, gf)}"  # noqa: E731
prim_trials = fig11.set_index("primitive")
meat = grasp_trials[grasp_trials["mesh"] == "YcbPottedMeatCan"]
paper_ok, ours_ok = (t.set_index(["mesh", "seed"]).success.astype(bool) for t in (grasp_trials, fb_trials))
dev = sweep_dev.set_index(["setting", "primitive"]).successes
dev_said = lambda prim, ks=list(DEV_SETTINGS)[:2]: " → ".join(f"{int(dev[(k, prim)])} of {n_sweep_dev}" for k in ks)  # noqa: E731,E501
no_fit = ("YcbMustardBottle", "YcbBanana", "YcbPowerDrill")
pts = points_dev.set_index(["setting", "shape"])
pts_said = lambda shape, i, j: " → ".join(  # noqa: E731
    f"{int(pts.successes[(k, shape)])} of {int(pts.trials[(k, shape)])}" for k in np.array(list(POINTS_DEV))[[i, j]])
prose.glue(
    gr_trials=prose.num(n_grasp_trials), gr_cracker=lifted("YcbCrackerBox"), gr_meat=lifted("YcbPottedMeatCan"),
    gr_ch7_boxes=f"{int(prim_trials.successes['hexahedron'])} of {int(prim_trials.trials['hexahedron'])}",
    gr_cracker_wide=prose.num(fails.loc["wider than the opening", "YcbCrackerBox"]),
    gr_cracker_wide_ours=prose.num(fails_fb.loc["wider than the opening", "YcbCrackerBox"]),
    gr_meat_cyl=prose.num((meat.predicted == "cylinder").sum()),
    gr_meat_cyl_lifted=prose.num(((meat.predicted == "cylinder") & meat.success.astype(bool)).sum()),
    gr_brick=both_lifted("YcbFoamBrick"), gr_strawberry=both_lifted("YcbStrawberry"),
    gr_brick_contact=prose.num(fails.loc["no finger contact", "YcbFoamBrick"]),
    gr_strawberry_contact=prose.num(fails.loc["no finger contact", "YcbStrawberry"]),
    gr_contact_ours=prose.num(fails_fb.loc["no finger contact"].sum()),
    gr_dev_box=dev_said("hexahedron"), gr_dev_sphere=dev_said("sphere"), gr_dev_cyl=dev_said("cylinder"),
    gr_dev_lying=dev_said("cylinder", list(DEV_SETTINGS)[1:]),
    gr_soup=both_lifted("YcbTomatoSoupCan"), gr_chips=both_lifted("YcbChipsCan"),
    gr_soup_unreachable=prose.num(fails.loc["no reachable grasp", "YcbTomatoSoupCan"]),
    gr_chips_unreachable=prose.num(fails.loc["no reachable grasp", "YcbChipsCan"]),
    gr_soup_unreachable_ours=prose.num(fails_fb.loc["no reachable grasp", "YcbTomatoSoupCan"]),
    gr_chips_unreachable_ours=prose.num(fails_fb.loc["no reachable grasp", "YcbChipsCan"]),
    gr_chips_slip=prose.num(fails_fb.loc["slip during the lift", "YcbChipsCan"]),
    gr_bottle=both_lifted("YcbMustardBottle"), gr_banana=both_lifted("YcbBanana"), gr_drill=both_lifted("YcbPowerDrill"),
    gr_wide_all=prose.num(sum(fails.loc["wider than the opening", m] for m in no_fit)),
    gr_no_fit_n=prose.num(sum(int(g.trials[m]) for m in no_fit)),
    gr_bottle_cyl=("in every trial" if g.predicted_cylinder["YcbMustardBottle"] == g.trials["YcbMustardBottle"]
                   else f"in {int(g.predicted_cylinder['YcbMustardBottle'])} of {int(g.trials['YcbMustardBottle'])} trials"),
    gr_fb_wide_drill=prose.num(fails_fb.loc["wider than the opening", "YcbPowerDrill"]),
    gr_banana_unreachable=prose.num(fails_fb.loc["no reachable grasp", "YcbBanana"]),
    gr_slab_drill=prose.num(((fb_trials["mesh"] == "YcbPowerDrill") & (fb_trials.surface == "slab")).sum()),
    gr_slab_drill_lifted=prose.num(((fb_trials["mesh"] == "YcbPowerDrill") & (fb_trials.surface == "slab")
                                    & fb_trials.success.astype(bool)).sum()),
    gr_banana_slip=prose.num(fails_fb.loc["slip during the lift", "YcbBanana"]),
    gr_drill_slip=prose.num(fails_fb.loc["slip during the lift", "YcbPowerDrill"]),
    gr_pts_bar=pts_said("bent bar", 0, 1), gr_pts_block=pts_said("handled block", 1, 2),
    gr_targets="; ".join(f"{'these reach it' if ok else 'these miss it'}: " + (", ".join(reached(gf, ok)) or "none")
                         for ok in (True, False)),
    gr_targets_rounded="; ".join(f"{'these reach it' if ok else 'these miss it'}: "
                                 + (", ".join(reached(gr, ok)) or "none") for ok in (True, False)),
    gr_rounded=", ".join(f"{m.removeprefix('Ycb')} {lifted(m, gf)} → {int(gr.successes[m])}" for m in GRASP_OBJECTS
                         if int(gr.successes[m]) != int(gf.successes[m])) or "no object's count changed",
    gr_rounded_all=prose.pct(rounded_trials.success.astype(bool).mean()),
    gr_rd_seen=", ".join(f"{m.removeprefix('Ycb')} {int(gf.predicted_hexahedron[m])} → {int(gr.predicted_hexahedron[m])}"
                         for m in GRASP_OBJECTS if gr.primitive[m] == "hexahedron"),
    gr_rd_cracker_failed=prose.num(int(gr.trials["YcbCrackerBox"] - gr.successes["YcbCrackerBox"])),
    gr_rd_cracker_wide=prose.num(grasp_experiment.failure_table(rounded_trials, by="mesh")
                                 .loc["wider than the opening", "YcbCrackerBox"]),
    gr_fb_gained=prose.num((~paper_ok & ours_ok).sum()), gr_fb_lost=prose.num((paper_ok & ~ours_ok).sum()),
    gr_fb_total=prose.num(len(paper_ok)),
    gr_paper_all=prose.pct(paper_ok.mean()), gr_ours_all=prose.pct(ours_ok.mean()),
    gr_ch7_n=prose.num(len(fig11_trials)),
    gr_ch7_wide=prose.num((fig11_trials.failure == "wider than the opening").sum()),
    gr_halfwidth=prose.points(((grasps.ci_high - grasps.ci_low) / 2).median()))

# %% mystnb={"figure": {"caption": "Grasping the everyday objects: the share of trials in which the JACO2 lifts and holds each YCB object (its primitive in brackets; *any*: none fits), by the paper's rules (orange) and with our four additions (box fallback, closing-sweep check, lying cylinders from above, grasps from the points; green) on the same trials; the black tick is chapter 7's rate for that primitive (Figure 11). Error bars: 95 % Wilson intervals.", "name": "fig-everyday-grasps"}, "image": {"alt": "Bar chart of grasp success per everyday object, two bars each: the paper's rules and our additions."}}
fig = plots_grasping.mesh_grasps(grasps, improved=grasps_fb, labels=("the paper's rules", "ours (four additions)"))
fig.savefig(out / "everyday_grasps.png", dpi=120)

# %% [markdown]
# One success and one failure of every object, with our additions (the trials are
# run again with the simulator's camera on; above each picture, the primitive the method
# chose, the trial's seed and its outcome at the last stage it reached):

# %% mystnb={"figure": {"caption": "The first lifted and the first failed trial of every everyday object with our four additions, at the last stage each reached: a pair of frames per object, lifted on the left, failed on the right (an empty panel where every trial of the object had the same outcome). Above each frame: the object, the outcome, then the primitive the method chose and the trial's seed.", "name": "fig-everyday-frames"}, "image": {"alt": "Pairs of simulator frames for each everyday object: a lifted trial and a failed trial."}}
examples = grasp_experiment.first_outcomes(fb_trials, net, settings_["ours"])
shots = []
blank = np.full((8, 8, 3), 255, np.uint8)
for m in GRASP_OBJECTS:
    for kind in ("lifted", "failed"):
        r = examples[m][kind]
        if r is None:
            n = int((fb_trials[fb_trials["mesh"] == m].success.astype(bool) == (kind == "lifted")).sum())
            shots.append((f"{m.removeprefix('Ycb')}: " + (f"never {kind}" if n == 0 else f"{kind} {n}×,\nnone repeated"),
                          blank))
            continue
        stage, image = r.frames[-1]                      # the last stage the trial reached
        outcome = "lifted" if r.success else r.failure
        shots.append((f"{m.removeprefix('Ycb')}\n{outcome}\n{r.predicted or 'nothing'}, seed {r.seed}", image))
fig = plots_grasping.trial_frames(shots, "A lifted and a failed trial of each object (ours)", ncols=4,
                                  figsize_per=(plots.PAGE_WIDTH / 4, 2.2), title_size=10)
fig.savefig(out / "everyday_grasp_frames.png", dpi=100)

# %% [markdown]
# **What the grasps show** ({glue:md}`gr_trials` trials an object, so one trial is a
# large step and an interval spans about ±{glue:md}`gr_halfwidth`).
#
# Counts below read "the paper's rules → ours".
#
# * **The boxes that fit the rules are mostly held.** The cracker box was lifted in
#   {glue:md}`gr_cracker` trials and the potted-meat can in {glue:md}`gr_meat` by the
#   paper's rules (chapter 7's primitive boxes: {glue:md}`gr_ch7_boxes`). In
#   {glue:md}`gr_cracker_wide` of the cracker box's trials every grasp the rules gave was
#   wider than the hand: lying on its broad face, its top is 16 × 21 cm, and the side
#   grasps close across a side that touches the desk. Our additions leave
#   {glue:md}`gr_cracker_wide_ours` of them so: in that pose the box is wider than the
#   12 cm opening across both its horizontal sides, and its 7 cm height could only be
#   gripped with a finger under the box, so no grasp of this hand exists until the box
#   is pushed or tipped. The potted-meat can was called a
#   cylinder in {glue:md}`gr_meat_cyl` trials and still lifted in
#   {glue:md}`gr_meat_cyl_lifted` of them: the top grasp across its "disk" closes across
#   the can's short side, which fits the hand.
# * **Small objects met the desk with the fingertips; the sweep check fixes that.** The
#   foam brick was lifted in {glue:md}`gr_brick` trials and the strawberry (4.5 cm) in
#   {glue:md}`gr_strawberry`. By the paper's rules the fingers closed without touching the
#   brick in {glue:md}`gr_brick_contact` trials and the strawberry in
#   {glue:md}`gr_strawberry_contact`: the grip-depth rule put the tool at half the
#   object's height above the desk, and the fingertips, curling inwards as they close,
#   met the desk and stalled short of it (our desk check tested the open hand only). On
#   the small simulated primitives that chose the check (the table above) it took boxes
#   from {glue:md}`gr_dev_box` lifted, spheres from {glue:md}`gr_dev_sphere` and
#   cylinders from {glue:md}`gr_dev_cyl`; with ours, {glue:md}`gr_contact_ours` trials
#   of the nine objects end with fingers that miss.
# * **Cans lying on their side are hard to reach by the paper's rules; from above they
#   are reached.** The soup can was lifted in {glue:md}`gr_soup` trials and the chips can
#   in {glue:md}`gr_chips`. By the paper's rules, in {glue:md}`gr_soup_unreachable` and
#   {glue:md}`gr_chips_unreachable` of their trials, with the can lying on its side,
#   every candidate grasp either brought the hand or the closing fingers onto the desk or
#   put the pre-grasp pose out of reach (with ours: {glue:md}`gr_soup_unreachable_ours`
#   and {glue:md}`gr_chips_unreachable_ours`). On the small simulated cylinders of the
#   development table, lifted with the sweep check alone → also grasped from above when
#   lying: {glue:md}`gr_dev_lying`. The long chips can slipped out during the lift in
#   {glue:md}`gr_chips_slip` trials with ours. Chapter 7's cylinders are wider and
#   shorter, so it never exercised the hand on these.
# * **Where no primitive fits, the paper's rules leave the hand nothing to try; the box
#   fallback and the grasps from the points give it a grasp, but not always a hold.** The
#   mustard bottle was lifted in {glue:md}`gr_bottle` trials, the banana in
#   {glue:md}`gr_banana`, the power drill in {glue:md}`gr_drill`. By the paper's rules,
#   {glue:md}`gr_wide_all` of their {glue:md}`gr_no_fit_n` trials had every grasp wider
#   than the hand's usable opening. The bottle was approximated as a cylinder
#   {glue:md}`gr_bottle_cyl`: the fitted cylinder is a short one, its axis through the
#   bottle's thin side and its diameter spanning the bottle's outline, and the rules close
#   across the diameter; its box has a side inside the opening. The drill lying on its
#   side is wider than the hand every way its box can be taken; with ours it was grasped
#   across a slab of its own points in {glue:md}`gr_slab_drill` trials and lifted in
#   {glue:md}`gr_slab_drill_lifted` of them, and {glue:md}`gr_fb_wide_drill` trials are left
#   with every grasp wider than the hand. The thin banana (3.8 cm), whose grasps the sweep
#   check gave up in the last run (their closing fingers reached the desk even with the
#   hand raised to the banana's top), is now gripped with the hand up to 1 cm higher, and
#   {glue:md}`gr_banana_unreachable` of its trials are left with no grasp the arm can
#   execute. What is left with ours is holding on: {glue:md}`gr_banana_slip` of the
#   banana's trials and {glue:md}`gr_drill_slip` of the drill's end with the object
#   slipping out of the two fingers during the lift (the frames above show one of each);
#   the banana is mostly gripped across its box, whose narrow side spans the banana's bend,
#   not the banana itself.
# * **Over all {glue:md}`gr_fb_total` trials** the share lifted goes from
#   {glue:md}`gr_paper_all` with the paper's rules to {glue:md}`gr_ours_all` with ours:
#   {glue:md}`gr_fb_gained` trials gained and {glue:md}`gr_fb_lost` lost. Our targets were
#   at least 80 % for every object with a primitive and 60 % for the others; with ours,
#   {glue:md}`gr_targets`.
# * **With the network trained also with rounded shapes** (the section above; our four
#   additions as before, the same trials) the share lifted is {glue:md}`gr_rounded_all`.
#   The objects whose count moved (ours with chapter 3's network → with this one):
#   {glue:md}`gr_rounded`. The boxes are seen as hexahedra more often (trials, chapter 3's
#   network → this one: {glue:md}`gr_rd_seen`); of the cracker box's
#   {glue:md}`gr_rd_cracker_failed` failed trials, {glue:md}`gr_rd_cracker_wide` are its
#   pose lying flat, where every grasp is wider than the hand. Against the targets,
#   {glue:md}`gr_targets_rounded`.
#
# These meshes were never used to train or tune anything: no grasp setting above was
# adjusted to them (the rounded-shape network's one development step is told in its
# section; the box fallback and the lying-cylinder grasp have no parameter; their ideas came
# from the bottle and the lying cans; the sweep check's was chosen on simulated
# primitives, and its 1 cm and the grasps from the points on the two shapes made of
# boxes, after the banana and the drill had failed in the last run), and chapter 7's
# settings (mass 200 g, friction, finger torque) stay as they were. On those two shapes
# (the second development table) the 1 cm took the bent bar from {glue:md}`gr_pts_bar`
# lifted, and the grasps from the points the handled block from {glue:md}`gr_pts_block`.
