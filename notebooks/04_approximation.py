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
# # 4. Object primitives: fusion and fitting (Figure 9 a, b)

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_test_scenes = 30       # the paper-sized test set: 30 scenes of 10 objects
figure_scenes = 3        # scenes drawn as Figure 9
n_train_scenes = 150     # the network of chapter 3 (same configuration: loaded from the cache)
n_val_scenes = 60
epochs = 5
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_test_scenes": 2,
        "figure_scenes": 1,
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
    },
}

# %% [markdown]
# With every surface segment scored by the network (chapter 3), each object gets its
# primitive and its shape:
#
# **Fusion** (`repro.fusion`, paper Sec. 2.2 and 3.1). The likelihoods of an object's
# segments are integrated per surface primitive; the surface primitive with the largest
# integrated likelihood names the object primitive through the paper's Figure 1
# (rectangle → hexahedron; disk or cylindrical surface → cylinder; spherical cap →
# sphere). The paper does not say how it integrates. Our default is the
# **point-weighted sum** of the likelihoods: a segment counts in proportion to its
# number of points, so the well-seen surfaces decide and a speck at a rim cannot. The
# alternatives are compared below.
#
# **Fitting** (`repro.fitting`). One view shows one side of an object; the support plane
# closes the other: a box reaches down to the desk, a cylinder stands or lies on it, a
# sphere touches it. Boxes: the minimum-area rectangle of the points projected on the
# desk, and the height of the top. Cylinders: a standing and a lying hypothesis, each an
# algebraic circle fit constrained by the desk, the better one kept; "better" counts the
# points' distances and how well their normals agree with the normals the pose predicts
# (distances alone can take a standing cylinder for a fatter lying one), and the lying
# axis is tried from both in-plane directions of the normals (an end disk's normals can
# swing the estimate by 90°). Spheres: an algebraic fit with the centre one radius above
# the desk.
#
# `repro.pipeline.approximate(scan)` runs everything from the scan to grasps; chapter 5
# covers the grasp rules.

# %%
from pathlib import Path

import pandas as pd
from IPython.display import HTML, display

from repro import fusion, io, network, paper, paths, plots, prose
from repro.data.scans import load_or_simulate
from repro.data.seeds import test_seeds
from repro.data.segments import DataConfig
from repro.eval import matching, rates
from repro.pipeline import PipelineConfig, approximate
from repro.primitives import ObjectPrimitive
from repro.training import train_or_load

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
net, _, _ = train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                          network.TrainConfig(epochs=epochs))

# %% [markdown]
# ## Figure 9 (a) and (b): three test scenes
#
# Input (the colour image the simulator renders beside the depth), and the fitted
# primitives drawn as points on their surfaces: red hexahedra, green cylinders, blue
# spheres, as in the paper.

# %%
scans = list(load_or_simulate(test_seeds(n_test_scenes)))
results = [approximate(s, net) for s in scans]
fig = plots.figure9(scans[:figure_scenes], results[:figure_scenes])
fig.savefig(out / "fig9_approximation.png", dpi=100)

# %% [markdown]
# ## Object primitives on the test scenes
#
# Every true object is matched with the estimate that covers most of its pixels.

# %%
matches = pd.concat([matching.match_objects(s, r).assign(scene=i) for i, (s, r) in enumerate(zip(scans, results))],
                    ignore_index=True)
n, k = len(matches), int(matches.correct.sum())
lo, hi = rates.wilson_interval(k, n)
names = [o.label for o in ObjectPrimitive]
cm = rates.confusion_matrix([names.index(t) for t in matches.true],
                            [names.index(p) if p else 0 for p in matches.predicted], 3)
summary = pd.DataFrame([{
    "objects": n, "correct": k, "rate": k / n, "ci_low": lo, "ci_high": hi, "paper_rate": paper.FIG8_OBJECT_PRIMITIVE["proposed"],
    "not_found": int((~matches.found).sum()),
    "median_size_error_m": matches.size_error.median(), "p90_size_error_m": matches.size_error.quantile(0.9),
    "median_center_error_m": matches.center_error.median(),
    "median_cylinder_axis_error_deg": matches.axis_error_deg.median(),
    **rates.per_class_rates(cm, names)}])
display(summary.T.rename(columns={0: "value"}).round(4))
summary.to_csv(out / "approximation_scores.csv", index=False)
prose.glue(approx_rate=prose.pct(k / n), approx_size=f"{1000 * matches.size_error.median():.1f} mm",
           paper8_proposed=prose.pct(paper.FIG8_OBJECT_PRIMITIVE["proposed"]))
fig = plots.confusion(cm, names, f"object primitive: {100 * k / n:.1f} % right (paper 94.7 %)")
fig.savefig(out / "approximation_confusion.png", dpi=110)

# %% [markdown]
# Our targets were at least 95 % of the objects right (the paper reports
# {glue:md}`paper8_proposed`) and a median size error of at most 1 cm (small against the
# hand's 12 cm opening); here {glue:md}`approx_rate` are right and the median size error
# is {glue:md}`approx_size`. Our test
# scenes are simulated with the noise model of chapter 1; the paper's were recorded with a
# real Kinect V2, whose errors (multipath on concave corners, reflective materials, edge
# artefacts) our model does not have. Chapter 6 puts this number beside the paper's
# baselines.
#
# Fit errors by primitive (metres; axis error in degrees):

# %%
display(matches[matches.correct].groupby("true")[["size_error", "center_error", "axis_error_deg"]]
        .describe(percentiles=[0.5, 0.9]).T.round(4))

# %% [markdown]
# ## How to integrate the likelihoods
#
# The same segments and likelihoods, fused by each rule of `repro.fusion`:

# %%
rows = []
for method in fusion.METHODS:
    cfg = PipelineConfig(fusion=method)
    res = [approximate(s, net, cfg) for s in scans]
    m = pd.concat([matching.match_objects(s, r) for s, r in zip(scans, res)])
    rows.append({"fusion": method, "objects": len(m), "correct": int(m.correct.sum()), "rate": m.correct.mean()})
fusion_table = pd.DataFrame(rows)
display(fusion_table.round(4))
fusion_table.to_csv(out / "fusion_comparison.csv", index=False)

# %% [markdown]
# ## Real scans it has never seen
#
# The floor scan with the milk carton (a hexahedron), the Clorox jug (a cylinder with a
# handle) and the detergent bottle (ambiguous), and the stereo scan of a mug (a cylinder
# with a handle). Nothing was tuned on them; the network never saw a real scan.

# %%
real_results = {}
for name in ("milk_cartoon_all_small_clorox.pcd", "table_scene_mug_stereo_textured.pcd"):
    real = io.load_scan(paths.data_dir() / "real" / name)
    res = approximate(real, net)
    real_results[name] = res
    big = [o for o in res.objects if o.points >= 3000]
    display(pd.DataFrame([{"object": o.object_label, "points": o.points, "primitive": o.primitive.label,
                           **{k: round(v, 3) for k, v in o.likelihoods.items()},
                           "extents (cm)": " × ".join(f"{100 * x:.1f}" for x in o.fit.extents) if o.fit else ""}
                          for o in big]))
    fig = plots.figure9([real], [res], figsize=(15, 4.2))

# %% [markdown]
# The three large objects on the floor are found and fitted; small clusters at the top
# border (furniture cut by the image edge) are approximated too, as nothing marks them
# as not-desk-objects. See the chapter text of the book for our reading of each case.
#
# ## Turn it yourself
#
# One test scene in 3-D (drag to rotate, scroll to zoom).

# %%
display(HTML(plots.interactive_view(scans[0], results[0]).to_html(include_plotlyjs=True, full_html=False)))
