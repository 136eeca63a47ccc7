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
# # The approximation experiment: Figures 7 and 8

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_test_scenes = 30       # the paper's test set: 30 scenes of 10 objects
n_train_scenes = 150     # the network of chapter 3 (loaded from the cache)
n_val_scenes = 60
epochs = 5
n_curvature_scenes = 150 # training scenes the curvature baseline learns its class centres from
n_superquadric_scenes = 30  # training scenes the superquadric peer learns its round-exponent threshold from
# Ablations: networks retrained at other grid sizes and training-set sizes use a smaller
# protocol (these scenes and epochs) so that the chapter stays within minutes.
n_ablation_train_scenes = 30
n_ablation_val_scenes = 20
ablation_epochs = 3
ablation_grid_sizes = [20, 30]
ablation_train_sizes = [15, 30]
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_test_scenes": 1,
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
        "n_curvature_scenes": 4,
        "n_superquadric_scenes": 2,
        "n_ablation_train_scenes": 2,
        "n_ablation_val_scenes": 1,
        "ablation_epochs": 1,
        "ablation_grid_sizes": [20],
        "ablation_train_sizes": [2],
    },
}

# %% [markdown]
# The paper's headline comparison (Sec. 4.2). **Figure 7**: how often a surface segment
# gets the right surface primitive, the proposed 3D-DNN against a RANSAC model-fitting
# baseline (paper: {glue:md}`paper7_proposed` against {glue:md}`paper7_ransac`).
#
# **Figure 8**: how often an object gets the right object primitive, the proposed method
# against a curvature method (the paper's [6]) and end-to-end 3D ShapeNets (paper:
# {glue:md}`paper8_proposed` against a best baseline of {glue:md}`paper8_e2e`).
#
# Beyond the paper, both figures carry a state-of-the-art non-learned peer: **Efficient
# RANSAC** (Schnabel, Wahl and Klein 2007) as implemented in CGAL, and Figure 8 a
# **superquadric** fitted to each object (Solina and Bajcsy 1990). The chapter ends with
# ablations: step 2 of the segmentation, the grid size N, the sensor noise and the
# training-set size. `scripts/regress.sh` regenerates every result of the book and
# compares it with `results/` (the Reproducibility chapter gives the tolerances).
#
# **Protocol.** The 30 test scenes (10 objects each, seeds disjoint from every training
# and validation scene), Kinect V2 noise on; segments of at least 30 points from the
# step-2 segmentation of chapter 2. A segment counts as a success when the method's
# surface primitive equals the majority ground truth of its points. Both methods see the
# same segments and the same normals.
#
# **The RANSAC baseline** (`repro.baselines.ransac`). The paper only names it. Ours fits a
# plane, a cylinder and a sphere to each segment (200 minimal samples each; a point
# supports a model within 4 mm and 30° of it), keeps the best-supported model, prefers the
# simpler one when it explains at least 97 % as many points, and tells a rectangle from a
# disk by the outline: a circle is fitted to the corners of the inliers' convex hull, and
# corners that stray from it by more than 6 % of its radius on average make a rectangle.
#
# **Efficient RANSAC (CGAL)** (`repro.baselines.efficient_ransac`): CGAL's shape detection
# run on each segment's points and normals, planes, cylinders and spheres, at the same
# 4 mm and 30° as our RANSAC; the detected shape explaining most points names the
# segment (a plane is a rectangle or a disk by the same outline test). Nothing was tuned;
# a segment where CGAL detects no shape gets no answer and counts as a failure. CGAL's
# random generator cannot be seeded from Python, so this row moves by a few segments
# (one or two points) between runs.

# %% tags=["hide-input"]
from pathlib import Path

import pandas as pd
from IPython.display import display

from repro import network, paper, paths, plots, prose
from repro.approximation_experiment import (CGAL_METHOD, RANSAC_VARIANTS, paired_comparison, proposed_scores,
                                            success_table, surface_predictions)
from repro.baselines.ransac import RansacConfig
from repro.camera import KinectV2Noise
from repro.data.scans import load_or_simulate
from repro.data.seeds import test_seeds
from repro.data.segments import DataConfig
from repro.eval import rates
from repro.primitives import ObjectPrimitive, SurfacePrimitive
from repro.scene import SceneConfig
from repro.segmentation import SegmentationConfig
from repro.training import train_or_load
from repro.voxel import VoxelConfig

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
prose.glue(paper7_proposed=prose.pct(paper.FIG7_SURFACE_PRIMITIVE["proposed"]),
           paper7_ransac=prose.pct(paper.FIG7_SURFACE_PRIMITIVE["RANSAC"]),
           paper8_proposed=prose.pct(paper.FIG8_OBJECT_PRIMITIVE["proposed"]),
           paper8_e2e=prose.pct(paper.FIG8_OBJECT_PRIMITIVE["end-to-end 3D ShapeNets"]))
net, _, _ = train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                          network.TrainConfig(epochs=epochs))
scans = list(load_or_simulate(test_seeds(n_test_scenes)))
pred = surface_predictions(scans, net, ransac_variants=RANSAC_VARIANTS)
print(f"{len(pred)} segments from {len(scans)} test scenes")

# %% tags=["hide-input"]
fig7 = success_table(pred, ["proposed", "RANSAC", CGAL_METHOD], paper.FIG7_SURFACE_PRIMITIVE)
display(prose.table(prose.method_table(fig7, per_class=False), name="tab-fig7", caption=(
    "Surface primitives on the test segments (the numbers of Figure 7 below): *n*, the "
    "segments; *right*, those whose surface primitive the method names right; then the share "
    "right with its 95 % Wilson interval in brackets; *paper*, the rate the paper reports on "
    "its real recordings (empty where it gives none). The rates per true surface primitive are "
    "in the confusion matrices of Figure 7's errors below.")))
fig7[["method", "n", "successes", "rate", "ci_low", "ci_high", "paper_rate"]].to_csv(out / "fig7.csv", index=False)

# %% mystnb={"figure": {"caption": "Paper's Figure 7, ours: the share of test segments whose surface primitive each method names right, our run (red) beside the paper's reported rate (grey). Error bars: 95 % Wilson intervals of our rates; the paper gives no intervals, and no bar where it gives no number.", "name": "fig-7"}, "image": {"alt": "Bar chart of surface-primitive success per method, ours beside the paper's."}}
fig = plots.bars_vs_paper(fig7, "Figure 7: surface primitive success")
fig.savefig(out / "fig7.png", dpi=120)

# %% mystnb={"figure": {"caption": "Where each method errs on the test segments: one confusion matrix per method, rows the true surface primitive, columns the named one, each cell the count and the share of its row. Segments in which CGAL detects no shape are left out of its matrix.", "name": "fig-7-confusion"}, "image": {"alt": "Three four-by-four confusion matrices of surface primitives: proposed, RANSAC, CGAL."}}
labels = [s.label for s in SurfacePrimitive]
matrices = []
for m in ("proposed", "RANSAC", CGAL_METHOD):
    ok = pred[m] != ""
    matrices.append((m.split(" (")[0], rates.confusion_matrix([labels.index(t) for t in pred.truth[ok]],
                                                              [labels.index(p) for p in pred[m][ok]], 4)))
fig = plots.confusions(matrices, labels)

# %% tags=["hide-input"]
print(f"segments CGAL detected no shape in: {(pred[CGAL_METHOD] == '').sum()} of {len(pred)}")
paired = pd.DataFrame([paired_comparison(pred, "proposed", m) for m in ("RANSAC", CGAL_METHOD)])
display(prose.table(prose.tidy(paired.set_index("methods").rename(columns={
    "items": "segments", "a_only": "only the proposed right", "b_only": "only the other right",
    "p_value": "p (exact McNemar)"})), name="tab-fig7-paired", caption=(
    "The proposed method against each baseline on the same segments: how many segments only one "
    "of the two names right, and the two-sided p-value of the exact McNemar test on those "
    "(the segments both name right, or both wrong, say nothing about which is better). A paired "
    "test says more than two overlapping intervals.")))
rate7 = dict(zip(fig7.method, fig7.rate))
prose.glue(fig7_proposed=prose.pct(fig7.rate[0]), fig7_ransac=prose.pct(rate7["RANSAC"]),
           fig7_cgal=prose.pct(rate7[CGAL_METHOD]), fig7_gap=prose.points(fig7.rate[0] - rate7["RANSAC"]),
           paper7_gap=prose.points(paper.FIG7_SURFACE_PRIMITIVE["proposed"] - paper.FIG7_SURFACE_PRIMITIVE["RANSAC"]),
           fig7_a_only=prose.num(paired.a_only[0]), fig7_b_only=prose.num(paired.b_only[0]),
           fig7_p=prose.num(paired.p_value[0], 3), fig7_segments=prose.num(len(pred)))

# %% [markdown]
# **How this compares with the paper.** Both our numbers are far above the paper's, and
# the gap between the methods is much smaller ({glue:md}`fig7_gap`, where the paper has
# {glue:md}`paper7_gap`).
# Our data are simulated: the shapes are exact primitives, the noise follows a published
# Kinect V2 model but has none of a real sensor's systematic errors (multipath at concave
# corners, reflective or dark materials, flying pixels beyond what we drop), and the
# segments come from a segmentation that finds nearly all surfaces whole
# (chapter 2). On such clean data RANSAC is a strong baseline: its millimetre-level
# inlier test is exactly what exact primitives with 1–3 mm noise reward. The paper's
# data were real Kinect V2 recordings, which make that test fragile; that fits its much
# larger gap, but we cannot check it without labelled real recordings. (Chapter 8 checks
# the shapes at least: on scanned meshes of real objects, with bevelled edges and rims,
# both methods lose ground and the gap grows, though it stays far from the paper's.) The
# proposed method is still ahead on our data ({glue:md}`fig7_proposed` against
# {glue:md}`fig7_ransac`); the two 95 % intervals overlap, and the paired count on the
# same {glue:md}`fig7_segments` segments says how much the lead is worth: the network is
# right where RANSAC is wrong on {glue:md}`fig7_a_only` segments, RANSAC right where the
# network is wrong on {glue:md}`fig7_b_only` (exact McNemar test, p = {glue:md}`fig7_p`).
# The size of the gap is where we differ from the paper: our target, a gap at least as
# large as the paper's, is not met on simulated data. Two checks of the obvious explanations, both below:
# RANSAC in its plainest form (no safeguards) is barely worse than ours, so the paper's
# low RANSAC rate is not explained by a naive implementation; and doubled sensor noise
# costs a network trained at the normal noise far more than RANSAC, while a network
# trained at the doubled noise does better there than one trained at the normal noise
# (the ablations at the end).
# RANSAC's few mistakes (confusion matrix above) are spread over rectangles, disks and
# cylindrical surfaces: outlines the corner test misreads, and curved patches another
# model explains about as well.
#
# **CGAL's Efficient RANSAC**, run as it comes at our thresholds, is below our own RANSAC
# ({glue:md}`fig7_cgal` here; its generator is seeded from the clock, so this moves by a
# point or two from run to run). Its mistakes are spread over
# rectangles, disks and cylindrical surfaces (see its confusion matrix). We think this is
# because it is built to split large scans into many shapes: on one segment it may
# explain the points by several, and the largest of them, a part of the face, then
# stands for the whole segment. It was not tuned, on purpose; it stands for what an
# off-the-shelf detector gives.

# %% [markdown]
# **How much of our RANSAC's rate its two safeguards are worth.** A point supports a
# model only when its normal agrees with the model's as well as its distance, and the
# simpler model wins when it explains nearly as many points. The paper does not say how
# its RANSAC chose; the plainest reading is "the model with most inliers names the
# surface". The same segments, with both safeguards taken away:

# %% tags=["hide-input"]
variants = success_table(pred, ["RANSAC", *RANSAC_VARIANTS], {})
display(prose.table(prose.method_table(variants, per_class=False), name="tab-ransac-variants", caption=(
    "Our RANSAC with and without its safeguards, on the same segments; the columns as in the "
    "Figure 7 table.")))
prose.glue(plain_ransac=prose.pct(variants.rate.iloc[-1]), full_ransac=prose.pct(variants.rate.iloc[0]))
variants[["method", "n", "successes", "rate", "ci_low", "ci_high"]].to_csv(out / "fig7_ransac_variants.csv",
                                                                          index=False)

# %% [markdown]
# The plain form gets {glue:md}`plain_ransac` against the full baseline's
# {glue:md}`full_ransac`: on segments this clean, the distance test alone nearly always
# lets the right model collect the most points. Whatever made the paper's RANSAC reach
# only {glue:md}`paper7_ransac`, a naive model choice does not explain it on our data.

# %% [markdown]
# ## Figure 8: object primitives against the curvature method and end-to-end 3D ShapeNets
#
# **Curvature method** (`repro.baselines.curvature`, after the paper's [6]). Boxes are flat,
# cylinders curved one way, spheres both ways. Per object point, the change of the normal
# per metre along the image row and column (5 pixels to either side) gives two curvature
# proxies; an object is described by the medians of their larger and smaller values, and
# named by the nearest class centre in log-curvature space, learnt on the training scenes.
#
# **End-to-end 3D ShapeNets** (`repro.baselines.end_to_end`). The same voxelization and
# layers as the proposed network, but fed whole objects and trained to name the object
# primitive directly (three classes), on the objects of the same training scenes with the
# same settings.
#
# **Efficient RANSAC (CGAL)** on the whole object: every shape it detects votes with its
# points for an object primitive through Figure 1 (rectangle → hexahedron, disk or
# cylindrical surface → cylinder, spherical cap → sphere).
#
# **Superquadric** (`repro.baselines.superquadric`; beyond the paper, a peer a user would
# pick today). One superquadric is fitted to each object's points by the classic least
# squares of Solina and Bajcsy (1990); of its two shape exponents, none round names a
# hexahedron, one a cylinder, both a sphere. An exponent counts as round above a
# threshold learnt on the first {glue:md}`sq_train_scenes` training scenes
# ({glue:md}`sq_threshold` here).
#
# All five methods share the segmentation's desk removal and object split.

# %% tags=["hide-input"]
from repro.approximation_experiment import SUPERQUADRIC_METHOD, object_predictions, object_success_table
from repro.baselines import curvature, end_to_end, superquadric
from repro.data.seeds import train_seeds

X, y = curvature.training_features_cached(train_seeds(n_curvature_scenes))
curv = curvature.fit(X, y)
e2e, e2e_history, e2e_val = end_to_end.train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                                                     network.TrainConfig(epochs=epochs))
sq_threshold = superquadric.threshold_from_scenes(train_seeds(n_superquadric_scenes))
objects = object_predictions(scans, net, e2e, curv, superquadric_threshold=sq_threshold)
fig8 = object_success_table(objects, ["curvature", CGAL_METHOD, SUPERQUADRIC_METHOD, "end-to-end 3D ShapeNets",
                                      "proposed"], paper.FIG8_OBJECT_PRIMITIVE)
display(prose.table(prose.method_table(fig8, per_class=False), name="tab-fig8", caption=(
    "Object primitives of the test objects (the numbers of Figure 8 below): *n*, the objects; "
    "*right*, those whose object primitive the method names right; then the share right with its "
    "95 % Wilson interval in brackets; *paper*, the rate the paper reports (empty where it gives "
    "none). The rates per true primitive are in the confusion matrices below.")))
fig8[["method", "n", "successes", "rate", "ci_low", "ci_high", "paper_rate"]].to_csv(out / "fig8.csv", index=False)
prose.glue(fig8_n=prose.num(len(objects)), fig8_proposed=prose.num(fig8.successes.iloc[-1]),
           sq_train_scenes=prose.num(n_superquadric_scenes), sq_threshold=prose.num(sq_threshold, 2),
           fig8_sq=prose.num(fig8.successes[fig8.method == SUPERQUADRIC_METHOD].iloc[0]),
           fig8_e2e=prose.num(fig8.successes[fig8.method == "end-to-end 3D ShapeNets"].iloc[0]),
           paper8_lead=prose.points(paper.FIG8_OBJECT_PRIMITIVE["proposed"]
                                    - paper.FIG8_OBJECT_PRIMITIVE["end-to-end 3D ShapeNets"]))

# %% mystnb={"figure": {"caption": "Paper's Figure 8, ours: the share of test objects whose object primitive each method names right, our run (red) beside the paper's reported rate (grey; the paper's text gives no number for the curvature method, and CGAL is not in the paper). Error bars: 95 % Wilson intervals of our rates; the paper gives no intervals, and no bar where it gives no number.", "name": "fig-8"}, "image": {"alt": "Bar chart of object-primitive success per method, ours beside the paper's."}}
fig = plots.bars_vs_paper(fig8, "Figure 8: object primitive success")
fig.savefig(out / "fig8.png", dpi=120)

# %% mystnb={"figure": {"caption": "Where the baselines err on the test objects: rows the true object primitive, columns the named one, each cell the count and the share of its row (the proposed method's matrix is chapter 4's).", "name": "fig-8-confusion"}, "image": {"alt": "Four three-by-three confusion matrices of object primitives: curvature, CGAL, superquadric, end-to-end."}}
onames = [o.label for o in ObjectPrimitive]
matrices = []
for m in ("curvature", CGAL_METHOD, SUPERQUADRIC_METHOD, "end-to-end 3D ShapeNets"):
    ok = objects[m] != ""
    matrices.append((m.split(" (")[0], rates.confusion_matrix([onames.index(t) for t in objects.truth[ok]],
                                                              [onames.index(p) for p in objects[m][ok]], 3)))
fig = plots.confusions(matrices, onames)

# %% [markdown]
# **How this compares with the paper.** The order of the baselines is the paper's:
# end-to-end 3D ShapeNets ahead, the curvature method last (the paper's text gives no
# number for it), with CGAL's Efficient RANSAC voting by points between them. On our
# clean simulated data both networks are far above the paper's rates: of the
# {glue:md}`fig8_n` objects, the proposed method names {glue:md}`fig8_proposed` right and
# end-to-end 3D ShapeNets {glue:md}`fig8_e2e`, so the proposed method's
# {glue:md}`paper8_lead` lead in the paper cannot show here: our data neither confirm nor
# refute it. The paper's reason for the advantage (a
# surface is a simpler shape to learn than a whole object) would matter most where the
# data are hardest, which ours are not. The curvature method names spheres reliably and
# does worst on cylinders (see its confusion matrix): its curvature
# proxies come from normals whose noise, at the Kinect's millimetre level, is of the same
# order as a large cylinder's curvature, and box creases inflate a box's curvature.

# %% [markdown]
# ## Ablations
#
# What each ingredient is worth, measured by the proposed method's surface success
# (Figure 7's measure) and object success (Figure 8's) on the same 30 test scenes.
#
# * **Step 2 of the segmentation off**: the network of chapter 3 (trained on step-2
#   segments) classifies the step-1 segments.
# * **Sensor noise**: the test scenes simulated again without noise and with the
#   Kinect V2 model's axial and lateral spread doubled (`KinectV2Noise(scale=2)`); the
#   network is the one of chapter 3, trained with the noise on. Two more rows meet the
#   doubled noise with small-protocol networks (below) trained at the normal and at the
#   doubled noise. RANSAC runs on the same segments, at doubled noise also with its 4 mm
#   inlier distance doubled.
# * **Grid size N** and **training-set size**: networks trained again on the first
#   training scenes with the smaller protocol set at the top of this notebook (fewer scenes
#   and epochs than chapter 3, so that four more trainings take minutes, not an hour);
#   the row "chapter 3 network" is the full protocol for reference. 3D ShapeNets' third
#   layer has a 4³ kernel that needs 26 voxels a side to fit; at N = 20 it shrinks to the
#   2³ that is left (the padding of the grid scales with N: 2, 3, 4 voxels).

# %% tags=["hide-input"]
rows = [{"ablation": "reference", "setting": "chapter 3 network", **proposed_scores(scans, net),
         "ransac_surface_rate": float((pred.RANSAC == pred.truth).mean())}]
rows.append({"ablation": "segmentation", "setting": "step 1 only (step 2 off)",
             **proposed_scores(scans, net, SegmentationConfig(step2=False))})
doubled = KinectV2Noise(scale=2.0)
scaled = "RANSAC, inlier distance scaled with the noise"
doubled_scans = doubled_baseline = None
for name, noise in (("noise off", KinectV2Noise(enabled=False)), ("noise doubled", doubled)):
    noisy = list(load_or_simulate(test_seeds(n_test_scenes), SceneConfig(noise=noise)))
    variant = {scaled: RansacConfig(distance=noise.scale * RansacConfig().distance)} if noise is doubled else None
    baseline = surface_predictions(noisy, net, cgal=False, progress=False, ransac_variants=variant)
    rows.append({"ablation": "sensor noise", "setting": name, **proposed_scores(noisy, net),
                 "ransac_surface_rate": float((baseline.RANSAC == baseline.truth).mean())})
    if noise is doubled:
        doubled_scans, doubled_baseline = noisy, baseline
ransac_doubled = float((doubled_baseline.RANSAC == doubled_baseline.truth).mean())
ransac_scaled = float((doubled_baseline[scaled] == doubled_baseline.truth).mean())
rows[-1]["ransac_scaled_surface_rate"] = ransac_scaled
small = network.TrainConfig(epochs=ablation_epochs)
for n in ablation_grid_sizes:
    data = DataConfig(n_train_scenes=n_ablation_train_scenes, n_val_scenes=n_ablation_val_scenes,
                      voxel=VoxelConfig(n=n, pad=max(1, round(3 * n / 30))))
    net_n, _, _ = train_or_load(data, small)
    rows.append({"ablation": "grid size N", "setting": f"N = {n} ({n_ablation_train_scenes} scenes)",
                 **proposed_scores(scans, net_n, vox_cfg=data.voxel)})
# Doubled noise met by a network trained at the normal noise and by one trained at doubled
# noise, both with the small protocol, on the doubled-noise test scenes of the row above.
data_doubled = DataConfig(n_train_scenes=n_ablation_train_scenes, n_val_scenes=n_ablation_val_scenes,
                          scene=SceneConfig(noise=doubled))
net_doubled, _, _ = train_or_load(data_doubled, small)
net_normal, _, _ = train_or_load(DataConfig(n_train_scenes=n_ablation_train_scenes,
                                            n_val_scenes=n_ablation_val_scenes), small)   # N = 30 above: cached
for trained, net_x in (("normal", net_normal), ("doubled", net_doubled)):
    rows.append({"ablation": "sensor noise",
                 "setting": f"noise doubled, trained at {trained} noise ({n_ablation_train_scenes} scenes)",
                 **proposed_scores(doubled_scans, net_x), "ransac_surface_rate": ransac_doubled,
                 "ransac_scaled_surface_rate": ransac_scaled})
for k in ablation_train_sizes:
    data = DataConfig(n_train_scenes=k, n_val_scenes=n_ablation_val_scenes)
    net_k, _, _ = train_or_load(data, small)
    rows.append({"ablation": "training scenes", "setting": f"{k} scenes (N = 30)", **proposed_scores(scans, net_k)})
ablations = pd.DataFrame(rows)
display(prose.table(ablations.set_index("setting").drop(columns=["ablation", "objects"])
        .rename(columns={"surface_rate": "surfaces right", "object_rate": "objects right",
                         "ransac_surface_rate": "RANSAC: surfaces right",
                         "ransac_scaled_surface_rate": "RANSAC, 8 mm: surfaces right"})
        .map(lambda v: v if isinstance(v, str) else ("" if v != v else (prose.pct(v) if v <= 1 else prose.num(v)))),
    name="tab-ablations", caption=(
    "The ablations, one setting a row: *segments*, the test segments the setting's segmentation "
    "gives; *surfaces right* and *objects right*, the shares of test segments and test objects "
    "the proposed method names right; *RANSAC: surfaces right*, our RANSAC on the same segments "
    "where the row measured it, and *RANSAC, 8 mm*, the same with its inlier distance doubled "
    "(doubled noise only). Rows marked with a scene count use the small training protocol.")))
ablations.to_csv(out / "ablations.csv", index=False)

# %% mystnb={"figure": {"caption": "The ablations at a glance: for each setting, the share of test segments whose surface primitive the proposed method names right (red) and of test objects whose object primitive it names right (blue); the black tick is our RANSAC on the same segments, where the row measured it. The first row is the full method; the small-protocol rows are networks trained on fewer scenes and epochs (see the text).", "name": "fig-ablations"}, "image": {"alt": "Horizontal bar chart of surface and object success per ablation setting, with RANSAC ticks."}}
fig = plots.ablation_bars(ablations)
fig.savefig(out / "ablations.png", dpi=110)

# %% tags=["hide-input"]


def ablation(setting, column):
    """One cell of the ablation table (NaN where this profile did not run the row)."""
    row = ablations[ablations.setting == setting]
    return float(row[column].iloc[0]) if len(row) else float("nan")


ref, step1 = "chapter 3 network", "step 1 only (step 2 off)"
trained = lambda kind: f"noise doubled, trained at {kind} noise ({n_ablation_train_scenes} scenes)"  # noqa: E731
prose.glue(
    abl_segments=prose.num(ablation(ref, "segments")), abl_step1_segments=prose.num(ablation(step1, "segments")),
    abl_step1_surfaces=prose.pct(ablation(step1, "surface_rate")),
    abl_step1_objects=prose.pct(ablation(step1, "object_rate")),
    abl_off_segments=prose.num(ablation("noise off", "segments")),
    abl_off_surfaces=prose.pct(ablation("noise off", "surface_rate")),
    abl_off_objects=prose.pct(ablation("noise off", "object_rate")),
    abl_doubled_segments=prose.num(ablation("noise doubled", "segments")),
    abl_doubled_surfaces=prose.pct(ablation("noise doubled", "surface_rate")),
    abl_doubled_objects=prose.pct(ablation("noise doubled", "object_rate")),
    abl_ransac_ref=prose.pct(ablation(ref, "ransac_surface_rate")),
    abl_ransac_off=prose.pct(ablation("noise off", "ransac_surface_rate")),
    abl_ransac_doubled=prose.pct(ransac_doubled), abl_ransac_scaled=prose.pct(ransac_scaled),
    abl_small_scenes=prose.num(n_ablation_train_scenes), abl_small_epochs=prose.num(ablation_epochs),
    abl_trained_normal=prose.pct(ablation(trained("normal"), "surface_rate")),
    abl_trained_doubled=prose.pct(ablation(trained("doubled"), "surface_rate")),
    abl_doubled_lead=prose.points(abs(ablation(trained("doubled"), "surface_rate") - ransac_doubled)),
    abl_doubled_side="ahead of" if ablation(trained("doubled"), "surface_rate") >= ransac_doubled else "behind",
    abl_ref_gap=prose.points(ablation(ref, "surface_rate") - ablation(ref, "ransac_surface_rate")),
    **{f"abl_n{n}": prose.pct(ablation(f"N = {n} ({n_ablation_train_scenes} scenes)", "surface_rate"))
       for n in (20, 30)},
    abl_few=prose.num(ablation_train_sizes[0]), abl_many=prose.num(ablation_train_sizes[-1]),
    abl_train_few=prose.pct(ablation(f"{ablation_train_sizes[0]} scenes (N = 30)", "surface_rate")),
    abl_train_many=prose.pct(ablation(f"{ablation_train_sizes[-1]} scenes (N = 30)", "surface_rate")),
    abl_full=prose.pct(ablation(ref, "surface_rate")), abl_full_scenes=prose.num(n_train_scenes),
    abl_full_epochs=prose.num(epochs))

# %% [markdown]
# **Reading the ablations** (the table above; also in `results/ablations.csv`).
#
# * **Step 2 is essential.** Without the merge the test scenes give
#   {glue:md}`abl_step1_segments` segments instead of {glue:md}`abl_segments`, and only
#   {glue:md}`abl_step1_surfaces` of them get the right surface primitive: the pieces of
#   a cylindrical side and the slivers along a box's edges are not what the network
#   learnt (it was trained on step-2 segments), and the object primitive drops to
#   {glue:md}`abl_step1_objects`. The paper's two-step design is what makes the surface
#   classifier work.
# * **Noise.** Doubling the Kinect V2 noise costs most: normals blur, surfaces split
#   ({glue:md}`abl_doubled_segments` segments instead of {glue:md}`abl_segments`), and the
#   chapter-3 network, trained at the normal noise, falls to
#   {glue:md}`abl_doubled_surfaces` of the surfaces and {glue:md}`abl_doubled_objects` of
#   the objects. Switching the noise *off* costs little ({glue:md}`abl_off_surfaces` of
#   the surfaces, {glue:md}`abl_off_objects` of the objects): without the grazing-angle
#   and edge dropouts, thin rims along depth edges survive as small segments of their own
#   ({glue:md}`abl_off_segments` segments), and those rims are where the network, trained
#   with noise on, errs. The last columns are our RANSAC on the same segments:
#   {glue:md}`abl_ransac_ref` at the normal noise, {glue:md}`abl_ransac_off` without noise
#   (the same rims) and {glue:md}`abl_ransac_doubled` with doubled noise, **far ahead of
#   the network trained at the normal noise**. That reversal is the network meeting a
#   noise it was not trained on, so two rows train the small-protocol network
#   ({glue:md}`abl_small_scenes` scenes, {glue:md}`abl_small_epochs` epochs) once at the
#   normal and once at the doubled noise and score both on the doubled-noise test
#   scenes: trained at the normal noise it gets {glue:md}`abl_trained_normal`, trained at
#   the doubled noise **{glue:md}`abl_trained_doubled`, {glue:md}`abl_doubled_lead`
#   {glue:md}`abl_doubled_side` RANSAC**. RANSAC, too, may be adapted to the noise: with
#   its inlier distance doubled to 8 mm it gets {glue:md}`abl_ransac_scaled`. A network
#   must be trained on the noise it meets; whether noisier data would widen the proposed
#   method's lead (at the normal noise {glue:md}`abl_ref_gap`, in the paper
#   {glue:md}`paper7_gap`) these small-protocol networks cannot say: they are far from
#   trained out (next items).
# * **Grid size.** At the smaller protocol: {glue:md}`abl_n20` of the surfaces at N = 20,
#   {glue:md}`abl_n30` at the paper's N = 30. (N = 40 was in this ablation once; with
#   2.4 times the voxels of N = 30 its network was the slowest of the chapter to train,
#   and it was left out to keep the full reproduction within its time.) After {glue:md}`abl_small_epochs` epochs on
#   {glue:md}`abl_small_scenes` scenes these networks are far from trained out (the
#   chapter-3 network gets {glue:md}`abl_full`), so the rows say how fast each grid learns
#   more than where it ends; with {glue:md}`abl_segments` segments one standard error is
#   at most about two points. (Each network is scored on the grid it
#   was trained on, padding included: an earlier version of this chapter scored N = 20
#   (and 40) with the padding of N = 30 and reported them five to six points lower.)
# * **Training-set size.** {glue:md}`abl_few` scenes give {glue:md}`abl_train_few`,
#   {glue:md}`abl_many` scenes {glue:md}`abl_train_many`, and the chapter-3 network ({glue:md}`abl_full_scenes` scenes,
#   {glue:md}`abl_full_epochs` epochs) {glue:md}`abl_full`.
