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
# # 6. The approximation experiment: Figures 7 and 8

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_test_scenes = 30       # the paper's test set: 30 scenes of 10 objects
n_train_scenes = 300     # the network of chapter 3 (loaded from the cache)
n_val_scenes = 60
epochs = 10
n_curvature_scenes = 300 # training scenes the curvature baseline learns its class centres from
# Ablations: networks retrained at other grid sizes and training-set sizes use a smaller
# protocol (these scenes and epochs) so that the chapter stays within minutes.
n_ablation_train_scenes = 60
n_ablation_val_scenes = 20
ablation_epochs = 5
ablation_grid_sizes = [20, 30, 40]
ablation_train_sizes = [15, 60]
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_test_scenes": 1,
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
        "n_curvature_scenes": 4,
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
# baseline (paper: 85.6 % against 57.7 %).
#
# **Figure 8**: how often an object gets the right object primitive, the proposed method
# against a curvature method (the paper's [6]) and end-to-end 3D ShapeNets (paper: 94.7 %
# against a best baseline of 88.0 %).
#
# Beyond the paper, both figures carry a state-of-the-art non-learned peer: **Efficient
# RANSAC** (Schnabel, Wahl and Klein 2007) as implemented in CGAL. The chapter ends with
# ablations: step 2 of the segmentation, the grid size N, the sensor noise and the
# training-set size. `scripts/regress.sh` regenerates every result of the book and
# compares it with `results/`; CI runs it (the README says how and within which
# tolerance).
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

# %%
from pathlib import Path

import pandas as pd
from IPython.display import display

from repro import evaluation, network, paths, plots
from repro.baselines.ransac import RansacConfig
from repro.camera import KinectV2Noise
from repro.dataset import load_or_simulate, test_seeds
from repro.experiment import (CGAL_METHOD, PAPER_FIG7, RANSAC_VARIANTS, paired_comparison, proposed_scores,
                              success_table, surface_predictions)
from repro.primitives import ObjectPrimitive, SurfacePrimitive
from repro.scene import SceneConfig
from repro.segmentation import SegmentationConfig
from repro.training import DataConfig, train_or_load
from repro.voxel import VoxelConfig

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
net, _, _ = train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                          network.TrainConfig(epochs=epochs))
scans = list(load_or_simulate(test_seeds(n_test_scenes)))
pred = surface_predictions(scans, net, ransac_variants=RANSAC_VARIANTS)
print(f"{len(pred)} segments from {len(scans)} test scenes")

# %%
fig7 = success_table(pred, ["proposed", "RANSAC", CGAL_METHOD], PAPER_FIG7)
display(fig7.round(4))
fig7[["method", "n", "successes", "rate", "ci_low", "ci_high", "paper_rate"]].to_csv(out / "fig7.csv", index=False)
fig = plots.bars_vs_paper(fig7, "Figure 7: surface primitive success")
fig.savefig(out / "fig7.png", dpi=120)

# %%
labels = [s.label for s in SurfacePrimitive]
for m in ("proposed", "RANSAC", CGAL_METHOD):
    ok = pred[m] != ""
    cm = evaluation.confusion_matrix([labels.index(t) for t in pred.truth[ok]],
                                     [labels.index(p) for p in pred[m][ok]], 4)
    fig = plots.confusion(cm, labels, f"{m}: surface primitives of the test segments")
print(f"segments CGAL detected no shape in: {(pred[CGAL_METHOD] == '').sum()} of {len(pred)}")
# the methods see the same segments: a paired test says more than two overlapping intervals
display(pd.DataFrame([paired_comparison(pred, "proposed", m) for m in ("RANSAC", CGAL_METHOD)]).round(4))

# %% [markdown]
# **How this compares with the paper.** Both our numbers are far above the paper's, and
# the gap between the methods is much smaller (a point or two, where the paper has 27.9).
# Our data are simulated: the shapes are exact primitives, the noise follows a published
# Kinect V2 model but has none of a real sensor's systematic errors (multipath at concave
# corners, reflective or dark materials, flying pixels beyond what we drop), and the
# segments come from a segmentation that finds about 97 % of the surfaces whole
# (chapter 2). On such clean data RANSAC is a strong baseline: its millimetre-level
# inlier test is exactly what exact primitives with 1–3 mm noise reward. The paper's
# data were real Kinect V2 recordings, which make that test fragile; that fits its much
# larger gap, but we cannot check it without labelled real recordings. (Chapter 8 checks
# the shapes at least: on scanned meshes of real objects, with bevelled edges and rims,
# the network loses about eleven points, RANSAC fourteen to seventeen, and the gap grows
# to 5–8 points, still far from 27.9.) The proposed
# method is still ahead on our data (recorded run: 99.6 % against 97.8 %); the two 95 %
# intervals overlap, and the paired count on the same segments (the table above: where
# one method is right and the other wrong) says how much the lead is worth. The size of
# the gap is where we differ from the paper, and the target of a gap at least as
# large as the paper's is not met. Two checks of the obvious explanations, both below:
# RANSAC in its plainest form (no safeguards) is barely worse than ours, so the paper's
# low RANSAC rate is not explained by a naive implementation; and doubled sensor noise
# costs a network trained at the normal noise far more than RANSAC, while a network
# trained at the doubled noise gets most of that back (the ablations at the end).
# RANSAC's few mistakes (confusion matrix above) are spread over rectangles, disks and
# cylindrical surfaces: outlines the corner test misreads, and curved patches another
# model explains about as well.
#
# **CGAL's Efficient RANSAC**, run as it comes at our thresholds, is below our own RANSAC
# (92.4 % in the recorded run, 92.1 %, 92.3 % and 93.2 % in other runs of the same
# code, 93.2 % and 93.9 % in runs of earlier code: its generator is seeded from the clock, so this moves by a
# point or two). Its mistakes are spread over
# rectangles, disks and cylindrical surfaces (see the per-class rates). We think this is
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

# %%
variants = success_table(pred, ["RANSAC", *RANSAC_VARIANTS], {})
display(variants.round(4))
variants[["method", "n", "successes", "rate", "ci_low", "ci_high"]].to_csv(out / "fig7_ransac_variants.csv",
                                                                          index=False)

# %% [markdown]
# In the recorded run the plain form gets 97.4 % against the full baseline's 97.8 %: on
# segments this clean, the distance test alone nearly always lets the right model collect
# the most points. Whatever made the paper's RANSAC reach only 57.7 %, a naive model
# choice does not explain it on our data.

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
# All four methods share the segmentation's desk removal and object split.

# %%
from repro.baselines import curvature, end_to_end
from repro.dataset import train_seeds
from repro.experiment import PAPER_FIG8, object_predictions, object_success_table

X, y = curvature.training_features_cached(train_seeds(n_curvature_scenes))
curv = curvature.fit(X, y)
e2e, e2e_history, e2e_val = end_to_end.train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                                                     network.TrainConfig(epochs=epochs))
if len(e2e_history):
    display(e2e_history.round(4).tail(3))
objects = object_predictions(scans, net, e2e, curv)
fig8 = object_success_table(objects, ["curvature", CGAL_METHOD, "end-to-end 3D ShapeNets", "proposed"], PAPER_FIG8)
display(fig8.round(4))
fig8[["method", "n", "successes", "rate", "ci_low", "ci_high", "paper_rate"]].to_csv(out / "fig8.csv", index=False)
fig = plots.bars_vs_paper(fig8, "Figure 8: object primitive success")
fig.savefig(out / "fig8.png", dpi=120)

# %%
onames = [o.label for o in ObjectPrimitive]
for m in ("curvature", CGAL_METHOD, "end-to-end 3D ShapeNets"):
    ok = objects[m] != ""
    cm = evaluation.confusion_matrix([onames.index(t) for t in objects.truth[ok]],
                                     [onames.index(p) for p in objects[m][ok]], 3)
    fig = plots.confusion(cm, onames, f"{m}: object primitives of the test objects")

# %% [markdown]
# **How this compares with the paper.** The order of the baselines is the paper's:
# end-to-end 3D ShapeNets ahead, the curvature method last (the paper's text gives no
# number for it), with CGAL's Efficient RANSAC voting by points between them. On our
# clean simulated data both networks are far above the paper's rates; in the recorded run
# both name every one of the 300 objects right (earlier runs: 299 and 297–299), so the
# proposed method's 6.7-point lead in the paper cannot show here: our data neither
# confirm nor refute it. The paper's reason for the advantage (a
# surface is a simpler shape to learn than a whole object) would matter most where the
# data are hardest, which ours are not. The curvature method names spheres reliably and
# does worst on cylinders (see its per-class rates and confusion matrix): its curvature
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
#   doubled noise. `ransac_surface_rate` is our RANSAC on the same segments;
#   `ransac_scaled_surface_rate`, at doubled noise, the same with its 4 mm inlier
#   distance doubled as well.
# * **Grid size N** and **training-set size**: networks trained again on the first
#   training scenes with the smaller protocol set at the top of this notebook (fewer scenes
#   and epochs than chapter 3, so that four more trainings take minutes, not an hour);
#   the row "chapter 3 network" is the full protocol for reference. 3D ShapeNets' third
#   layer has a 4³ kernel that needs 26 voxels a side to fit; at N = 20 it shrinks to the
#   2³ that is left (the padding of the grid scales with N: 2, 3, 4 voxels).

# %%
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
display(ablations.round(4))
ablations.to_csv(out / "ablations.csv", index=False)

# %% [markdown]
# **Reading the ablations** (numbers of the recorded run, `results/ablations.csv`).
#
# * **Step 2 is essential.** Without the merge the test scenes give about twice as many
#   segments, and only about half of them get the right surface primitive: the pieces of
#   a cylindrical side and the slivers along a box's edges are not what the network
#   learnt (it was trained on step-2 segments), and the object primitive drops to about
#   71 %. The paper's two-step design is what makes the surface classifier work.
# * **Noise.** Doubling the Kinect V2 noise costs most: normals blur, surfaces split
#   (780 segments instead of 542), and the chapter-3 network, trained at the normal
#   noise, falls to about 64 % of the surfaces and 81 % of the objects. Switching the
#   noise *off* costs little (98.3 % of the surfaces, every object): without the
#   grazing-angle and edge dropouts, thin rims along depth edges survive as small
#   segments of their own (577 segments), and those rims are where the network, trained
#   with noise on, errs. The last column is our RANSAC on the same segments: 97.8 % at
#   the normal noise, 93.6 % without noise (the same rims) and 82.9 % with doubled noise,
#   **far ahead of the network trained at the normal noise**. That reversal is the
#   network meeting a noise it was not trained on, so the two rows after the grid sizes
#   train the small-protocol network (60 scenes, 5 epochs) once at the normal and once
#   at the doubled noise and score both on the doubled-noise test scenes: trained at the
#   normal noise it gets 58.5 %, trained at the doubled noise **88.8 %, now 5.9 points
#   ahead of RANSAC** (82.9 %). RANSAC, too, may be adapted to the noise: with its inlier
#   distance doubled to 8 mm (last column) it gets 83.3 %, so the lead stays. Noisier
#   data do widen the gap in the proposed method's favour — from about 2 points to about
#   6 — provided the network is trained on them, but doubled Kinect noise alone is still
#   far from the paper's 27.9 points.
# * **Grid size.** At the smaller protocol the three grid sizes are close: 92.1 % of the
#   surfaces at N = 20, 94.3 % at the paper's N = 30, 94.5 % at N = 40 (a third layer
#   output of 8³ and a 30-million-weight first dense layer, the slowest to train in five
#   epochs). With 542 segments one standard error is about one point, so N = 30 and 40
#   are alike and N = 20 is a little behind. (Each network is scored on the grid it was
#   trained on, padding included: an earlier version of this chapter scored N = 20 and 40
#   with the padding of N = 30 and reported them five to six points lower.)
# * **Training-set size.** 15 scenes are far too few (about 74 %); 60 scenes reach about
#   94 %, and the chapter-3 network (300 scenes, 10 epochs) 99.6 %.
