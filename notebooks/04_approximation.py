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
# # Object primitives: fusion and fitting (Figure 9 a, b)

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
# spheres, as in the paper. Panel (c), the grasps, is drawn in chapter 5.

# %% mystnb={"figure": {"caption": "Paper's Figure 9 (a, b), ours, on three simulated test scenes (one a row, cut to the objects): (a) the input colour image; (b) each object's fitted primitive, its surface sampled as points over a pale copy of the image, coloured by object primitive (red hexahedron, green cylinder, blue sphere).", "name": "fig-9ab"}, "image": {"alt": "Three rows of desk scenes: input image and fitted primitives drawn in colour over it."}}
scans = list(load_or_simulate(test_seeds(n_test_scenes)))
results = [approximate(s, net) for s in scans]
fig = plots.figure9(scans[:figure_scenes], results[:figure_scenes], panels="ab")
fig.savefig(out / "fig9_approximation.png", dpi=100)

# %% [markdown]
# ## Object primitives on the test scenes
#
# Every true object is matched with the estimate that covers most of its pixels.

# %% tags=["hide-input"]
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
summary.to_csv(out / "approximation_scores.csv", index=False)
r = summary.iloc[0]
not_found = int(r.not_found)
display(prose.table(rates.class_rate_table(cm, names, total="all objects").rename_axis("true object primitive"),
                    name="tab-object-primitives", caption=(
    f"Object primitives on the test scenes, by true primitive and over all: *n*, the objects; "
    f"*right*, those whose object primitive the method names right; then the share right with "
    f"its 95 % Wilson interval in brackets (the paper reports {prose.pct(r.paper_rate)} on its "
    f"real recordings). {'No' if not not_found else prose.num(not_found)} true object"
    f"{'' if not_found == 1 else 's'} went unfound; an unfound object counts as wrong.")))
prose.glue(approx_rate=prose.pct(k / n),
           paper8_proposed=prose.pct(paper.FIG8_OBJECT_PRIMITIVE["proposed"]))

# %% mystnb={"figure": {"caption": "Object primitives of every test object: rows are the true primitive, columns the one the method chose (an object not found counts as a hexahedron miss); each cell gives the count and the share of its row.", "name": "fig-object-confusion"}, "image": {"alt": "Three-by-three confusion matrix of object primitives on the test scenes."}}
fig = plots.confusion(cm, names, f"object primitive: {prose.pct(k / n)} right")
fig.savefig(out / "approximation_confusion.png", dpi=110)

# %% [markdown]
# Our targets were at least 95 % of the objects right (the paper reports
# {glue:md}`paper8_proposed`) and a median size error of at most 1 cm (small against the
# hand's 12 cm opening); here {glue:md}`approx_rate` are right and the median size error
# of those is {glue:md}`approx_size`. Our test
# scenes are simulated with the noise model of chapter 1; the paper's were recorded with a
# real Kinect V2, whose errors (multipath on concave corners, reflective materials, edge
# artefacts) our model does not have. Chapter 6 puts this number beside the paper's
# baselines.
#
# Fit errors of the objects whose primitive is right, by primitive: the size error is the
# largest difference of an extent (millimetres), the centre error the distance of the
# centres, the axis error the angle between a cylinder's fitted and true axes (cylinders
# only: a box's or a sphere's orientation error is not an axis).

# %% tags=["hide-input"]
ok = matches[matches.correct]
fit_errors = ok.groupby("true").agg(
    objects=("size_error", "size"),
    **{"median size error (mm)": ("size_error", lambda v: 1000 * v.median()),
       "90th pct size error (mm)": ("size_error", lambda v: 1000 * v.quantile(0.9)),
       "median centre error (mm)": ("center_error", lambda v: 1000 * v.median())}).rename_axis("primitive")
fit_errors["median axis error (°)"] = ok.groupby("true").axis_error_deg.median().where(fit_errors.index == "cylinder", float("nan"))
fit_errors.loc["all"] = [len(ok), 1000 * ok.size_error.median(), 1000 * ok.size_error.quantile(0.9),
                         1000 * ok.center_error.median(), float("nan")]
display(prose.table(prose.tidy(fit_errors.round(1), 1), name="tab-fit-errors", caption=(
    "Fit errors of the objects whose primitive is right, by primitive and over all: *objects*, "
    "how many; *size error*, the largest difference of an extent (median and 90th percentile, "
    "millimetres); *centre error*, the distance between the fitted and the true centre; *axis "
    "error*, the angle between a cylinder's fitted and true axes (empty for the other "
    "primitives, whose orientation is not an axis).")))
prose.glue(approx_size=f"{fit_errors.loc['all', 'median size error (mm)']:.1f} mm")

# %% [markdown]
# ## How to integrate the likelihoods
#
# The same segments and likelihoods, fused by each rule of `repro.fusion`:

# %% tags=["hide-input"]
rows = []
for method in fusion.METHODS:
    cfg = PipelineConfig(fusion=method)
    res = [approximate(s, net, cfg) for s in scans]
    m = pd.concat([matching.match_objects(s, r) for s, r in zip(scans, res)])
    rows.append({"fusion": method, "objects": len(m), "correct": int(m.correct.sum()), "rate": m.correct.mean()})
fusion_table = pd.DataFrame(rows)
shown = pd.DataFrame([{"integration rule": fusion.DESCRIPTIONS[r.fusion], "n": r.objects,
                       **rates.rate_row(r.correct, r.objects)} for r in fusion_table.itertuples()])
display(prose.table(prose.rate_table(shown, index="integration rule").rename(
    columns={"n": "objects", "successes": "right"}), name="tab-fusion", caption=(
    "The object primitive by each way of integrating the segments' likelihoods, on the same "
    "test segments: *objects*, the test objects; *right*, those named right; then the share "
    "right with its 95 % Wilson interval in brackets.")))
fusion_table.to_csv(out / "fusion_comparison.csv", index=False)

# %% [markdown]
# ## Real scans it has never seen
#
# Two scans from the Point Cloud Library's test data, neither used to train or tune
# anything: a floor seen by a Kinect-class sensor with a milk carton (a box), a Clorox jug
# (a cylinder with a handle) and a detergent bottle (no primitive fits it well), and a
# stereo scan of a mug on a table (a cylinder with a handle). The network has never seen a
# real scan. Each table names the objects by our annotation of the images
# (`data/real/objects.json`: a pixel inside each object and the primitive a person would
# give it).

# %% tags=["hide-input"]
from repro.data.real import object_table

real_tables, real_scans, real_results = {}, {}, {}
for name in ("milk_cartoon_all_small_clorox.pcd", "table_scene_mug_stereo_textured.pcd"):
    real_scans[name] = io.load_scan(paths.data_dir() / "real" / name)
    real_results[name] = approximate(real_scans[name], net)
    real_tables[name] = object_table(name, real_results[name])
real_columns = ("*true primitive*: the primitive a person would give the object (our annotation); *found as*: the object primitive the method chose; *points*: the estimated object's points; *segments*: the surface segments it was cut into; *extents*: the fitted primitive's size (centimetres, as in chapter 1); *right*: whether the primitive is the annotated one (empty where no primitive fits).")
floor, mug = real_tables["milk_cartoon_all_small_clorox.pcd"], real_tables["table_scene_mug_stereo_textured.pcd"]
row = lambda t, name: t[t.object == name].iloc[0]  # noqa: E731
carton, jug, bottle, cup = row(floor, "milk carton"), row(floor, "Clorox jug"), row(floor, "detergent bottle"), row(mug, "mug")
clutter = floor[floor.object.str.startswith("not a desk object")]
said = lambda r: f"{'an' if r['found as'][0] in 'aeiou' else 'a'} {r['found as']} of {r['extents (cm)']} cm"  # noqa: E731
prose.glue(
    real_carton=said(carton), real_carton_right="right" if carton.right == "yes" else "wrong",
    real_carton_why=("its visible faces and its gabled top came out as one surface segment, bent across the "
                     "creases, and a bent surface is what the network knows as a cylindrical surface; the "
                     "cylinder fitted to that one segment lies on the floor, as wide as the carton's outline"
                     if carton.segments == 1 and carton["found as"] == "cylinder" else
                     f"it was cut into {carton.segments} segments"),
    real_jug=said(jug), real_jug_right="right" if jug.right == "yes" else "wrong",
    real_bottle=said(bottle), real_mug=said(cup), real_mug_right="right" if cup.right == "yes" else "wrong",
    real_clutter=(f"{prose.num(len(clutter))} more estimated object{'s' if len(clutter) > 1 else ''} at the image "
                  f"border (furniture cut by the edge of the view: {', '.join(said(r) for _, r in clutter.iterrows())}) "
                  f"{'are' if len(clutter) > 1 else 'is'} approximated too, as nothing marks "
                  f"{'them' if len(clutter) > 1 else 'it'} as not on the floor") if len(clutter) else
                 "nothing else of 3000 points or more is approximated")

# %% [markdown]
# **The floor scan** (a Kinect-class structured-light sensor, 640 × 480):

# %% tags=["hide-input"]
display(prose.table(floor.set_index("object"), name="tab-real-floor", caption=(
    "The objects estimated in the floor scan. " + real_columns)))

# %% mystnb={"figure": {"caption": "The floor scan: (a) the recording's colour image, (b) the primitive fitted to each estimated object, drawn as in Figure 9 (red hexahedron, green cylinder, blue sphere). The view is cut to the estimated objects, which include the furniture at the top border.", "name": "fig-real-floor"}, "image": {"alt": "Floor scan with a milk carton, a jug and a bottle; fitted primitives drawn over the image."}}
fig = plots.figure9([real_scans["milk_cartoon_all_small_clorox.pcd"]], [real_results["milk_cartoon_all_small_clorox.pcd"]],
                    panels="ab")

# %% [markdown]
# The Clorox jug becomes {glue:md}`real_jug` ({glue:md}`real_jug_right`), the detergent
# bottle {glue:md}`real_bottle`. The milk carton becomes {glue:md}`real_carton`, which is
# {glue:md}`real_carton_right`: {glue:md}`real_carton_why`. On our simulated scans a box's
# faces meet at sharp creases and step 2 keeps them apart (chapter 2); this old sensor's
# depth is coarser and smoother across a crease seen obliquely, and the carton is not a
# box at the top. Also, {glue:md}`real_clutter`.
#
# **The stereo scan of a mug** (a textured stereo camera, much noisier than a Kinect):

# %% tags=["hide-input"]
display(prose.table(mug.set_index("object"), name="tab-real-mug", caption=(
    "The objects estimated in the stereo scan of the mug; the columns as in the floor scan's table.")))

# %% mystnb={"figure": {"caption": "The stereo scan of a mug: (a) the colour image as stored in the file (the table carries the projected texture that stereo matching needs), (b) the fitted primitive of each estimated object.", "name": "fig-real-mug"}, "image": {"alt": "Stereo scan of a mug on a table with the fitted cylinder drawn over it."}}
fig = plots.figure9([real_scans["table_scene_mug_stereo_textured.pcd"]], [real_results["table_scene_mug_stereo_textured.pcd"]],
                    panels="ab")

# %% [markdown]
# The mug becomes {glue:md}`real_mug` ({glue:md}`real_mug_right`); its handle stays part
# of the object, as no primitive has one.
#
# ## Turn it yourself
#
# One test scene in 3-D (drag to rotate, scroll to zoom).

# %%
display(HTML(plots.interactive_view(scans[0], results[0]).to_html(include_plotlyjs=True, full_html=False)))
