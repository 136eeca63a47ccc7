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
# # The 3D-DNN: classifying surface segments

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_train_scenes = 150     # simulated training scenes (seeds 0..n-1)
n_val_scenes = 60        # validation scenes (seeds 50000..)
epochs = 5
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
    },
}

# %% [markdown]
# The paper's central claim (Sec. 2.2, 3.3) is that a surface is easier to recognise than
# a whole object. Each surface segment from chapter 2 becomes a 30 × 30 × 30 occupancy
# grid, and a 3D ShapeNets-style network (Wu et al. 2015) gives its likelihood of being a
# rectangle, a disk, a cylindrical surface or a spherical cap.
#
# **Voxelization** (`repro.voxel`). A segment is turned into its own frame before it is
# voxelized, because its type does not depend on how it lies in front of the camera:
#
# * *centre* — the midpoint of the segment's extent goes to the grid centre;
# * *orientation* — principal axes of the points become the grid axes (largest spread
#   first); the third axis, the segment's thin direction and roughly its mean normal, is
#   turned towards the camera so convex surfaces always bulge the same way; the first two
#   axes get the sign that makes the third central moment positive;
# * *scale* — one factor for all axes maps the largest extent onto 24 voxels, so shape
#   and aspect ratio are kept and absolute size is not (as in 3D ShapeNets: a 24³ core
#   padded by 3 voxels on each side).
#
# **Network** (`repro.network.ShapeNets3D`). The three convolutions and two fully connected
# layers of 3D ShapeNets. Wu et al. trained theirs generatively, as a convolutional deep
# belief network, and fine-tuned it; we train the same layers discriminatively from
# scratch (cross-entropy, ReLU, dropout 0.5, Adam with a one-cycle schedule, classes
# weighted by inverse frequency, mirror-image augmentation), which is today's standard
# and needs no pre-training data. On CPUs with native bfloat16 the arithmetic runs in
# bfloat16 (PyTorch autocast), which doubles the speed here; accuracy is unchanged.

# %% tags=["hide-input"]
from pathlib import Path

import numpy as np
import pandas as pd
from IPython.display import display

from repro import network, paper, paths, plots, prose
from repro.data.segments import DataConfig
from repro.eval import rates
from repro.training import train_or_load

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
display(prose.table(network.architecture_table(network.ShapeNets3D()).set_index("layer"), name="tab-architecture",
                    caption=("The network, layer by layer: *output shape*, the channels and the "
                             "voxel grid each layer hands on (channels × depth × height × width); "
                             "*parameters*, its learnt weights and biases.")))

# %% [markdown]
# ## Training data
#
# Training segments come from the step-2 segmentation of simulated training scenes
# (chapter 1's scanner, noise on), each labelled with the majority ground-truth surface
# primitive of its points; validation segments from other scenes. No scene seed is shared
# with the test scenes of the experiments (seeds from 1 000 000 on).

# %%
data = DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes)
train_cfg = network.TrainConfig(epochs=epochs)
net, history, (val_grids, val_labels, val_table) = train_or_load(data, train_cfg)
per_class = ", ".join(f"{int(k)} {name}" for name, k in zip(network.CLASS_NAMES, np.bincount(val_labels, minlength=4)))
print(f"training segments: {net.meta['n_train_segments']}; validation segments: {len(val_grids)} ({per_class})")

# %% [markdown]
# One validation segment of each kind, as the network sees it:

# %% mystnb={"figure": {"caption": "One validation segment of each surface primitive as the network sees it: its points voxelized into the 30 \u00d7 30 \u00d7 30 occupancy grid (filled voxels drawn), in the grid's own frame.", "name": "fig-voxels"}, "image": {"alt": "Four 3-D voxel grids, one per surface primitive."}}
examples = [int(np.flatnonzero(val_labels == c)[np.argmax(val_table.points.to_numpy()[val_labels == c])])
            for c in range(4) if (val_labels == c).any()]
fig = plots.voxel_grids([val_grids[i] for i in examples], [network.CLASS_NAMES[val_labels[i]] for i in examples])
fig.savefig(out / "voxel_examples.png", dpi=100)

# %% [markdown]
# ## Training curves

# %% mystnb={"figure": {"caption": "Training of the surface network, epoch by epoch: cross-entropy (left) and accuracy (right) on the training segments and on the held-out validation segments.", "name": "fig-training"}, "image": {"alt": "Two line plots: loss and accuracy against epoch for training and validation."}}
fig = plots.training_curves(history)
fig.savefig(out / "network_training.png", dpi=110)

# %% [markdown]
# ## Validation

# %% tags=["hide-input"]
proba = network.predict_proba(net, val_grids)
pred = proba.argmax(1)
cm = rates.confusion_matrix(val_labels, pred, 4)
accuracy = float((pred == val_labels).mean())
lo, hi = rates.wilson_interval(int((pred == val_labels).sum()), len(val_labels))
prose.glue(paper7_proposed=prose.pct(paper.FIG7_SURFACE_PRIMITIVE["proposed"]))
row = {"n": len(val_labels), "accuracy": accuracy, "ci_low": lo, "ci_high": hi,
       **rates.per_class_rates(cm, network.CLASS_NAMES)}
table = pd.DataFrame([row])
display(prose.table(rates.class_rate_table(cm, network.CLASS_NAMES, total="all segments").rename_axis(
    "true surface primitive"), name="tab-validation", caption=(
    "The network on the validation segments, by true surface primitive and over all: *n*, the "
    "segments; *right*, those it names right; then the share right with its 95 % Wilson "
    "interval in brackets.")))
table.to_csv(out / "network_validation.csv", index=False)

# %% mystnb={"figure": {"caption": "The network's answers on the validation segments: rows are the true surface primitive, columns the predicted one; each cell gives the count and the share of its row (the diagonal is right).", "name": "fig-val-confusion"}, "image": {"alt": "Four-by-four confusion matrix of the surface network on validation segments."}}
fig = plots.confusion(cm, network.CLASS_NAMES, f"validation: {100 * accuracy:.1f} % right")
fig.savefig(out / "network_confusion.png", dpi=110)

# %% [markdown]
# The validation accuracy is measured on *segments*, whatever their quality: a segment
# that mixes two true surfaces counts under its majority label. The paper's
# {glue:md}`paper7_proposed` (Figure 7) is measured on the test scenes with the whole pipeline; chapter 6 does the
# same with ours.
