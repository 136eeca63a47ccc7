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
# # Segmentation: desk, objects, surfaces (Figure 5)

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_test_scenes = 30       # scored scenes (the paper-sized test set: 30 scenes of 10 objects)
n_tune_scenes = 10       # training scenes for the threshold sweeps (never test scenes)
sweep_t_d = [0.008, 0.01, 0.015, 0.02, 0.03]
sweep_t_n = [15, 20, 25, 30, 35, 40, 45]
sweep_merge_ratio = [0.2, 0.4, 0.6, 0.8, 0.95]
sweep_boundary_angle = [5, 10, 15, 20, 25, 30]
sweep_lone_knn = [0, 4, 8, 12, 16]
mosd_scenes = 0          # mOSD scenes per split for the object-split section (0: all 45 learn, 49 test)
n_contact_scenes = 20    # simulated contact test scenes (seeds 3000000..)
real_bands = [0.002, 0.003, 0.0035, 0.004, 0.005, 0.006, 0.008, 0.01]   # support bands tried on the mOSD learn split
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_test_scenes": 2,
        "n_tune_scenes": 1,
        "sweep_t_d": [0.015],
        "sweep_t_n": [35],
        "sweep_merge_ratio": [0.6],
        "sweep_boundary_angle": [20],
        "sweep_lone_knn": [8],
        "mosd_scenes": 3,
        "n_contact_scenes": 2,
        "real_bands": [0.0035, 0.008],
    },
}

# %% [markdown]
# Everything downstream eats segments: the network classifies one surface segment at a
# time, so a surface cut in two or glued to its neighbour is a likely misclassification.
# The paper (Sec. 3.2) segments in two steps; before them the desk has to go and the
# objects have to be told apart.
#
# ~~~{table} The stages of the segmentation, in the order they run: what each does and the function of `repro.segmentation` that does it.
# :name: tab-segmentation-stages
#
# | stage | what we do | module function |
# |---|---|---|
# | support plane | our seeded RANSAC plane fit (200 hypotheses from a numpy generator; Open3D's threaded one gave slightly different planes from run to run) on every tenth valid point, refitted by least squares to its inliers; points within 8 mm, and behind it, are support | `segmentation.fit_support_plane`, `ransac_plane`, `refine_plane` |
# | normals | organized clouds: average the 3 × 3 window of object pixels, cross product of the row and column differences (the idea of PCL's integral-image normals); unorganized clouds: Open3D's k-d-tree estimator | `segmentation.grid_normals`, `knn_normals` |
# | lone pixels | pixels the grid leaves without a normal (no valid neighbour on their row or column) take one from their 8 nearest object candidates in 3-D and are linked to them — our addition, see below | `segmentation.lone_neighbours` |
# | objects | Euclidean clustering: connected components of pixel neighbours closer than 2 cm (compiled union-find) | `segmentation.segment` |
# | step 1 | region growing with the paper's Eq. 1 | `segmentation.region_growing` |
# | step 2 | merge neighbours whose boundary normals agree | `segmentation.merge_segments` |
# ~~~
#
# **Step 1** grows a segment from the smoothest free point. A neighbour $j$ of the current
# point $h$ joins when $\|p_h - p_j\| < t_d$ and its normal is close to the segment's
# running mean normal $n_h$. The paper prints the second test as $n_h \cdot n_j < t_n$;
# read literally this would join points whose normals *disagree*. We implement the
# evident intent, an angle below a threshold: $n_h \cdot n_j > \cos t_n$.
#
# Because the test is against the segment's *mean* normal, a curved surface (a cylinder's
# side, a sphere) is cut into patches once the mean drifts too far from the newest
# normals — the paper's Figure 5(a).
#
# **Step 2** looks at every pair of adjacent step-1 segments, counts the neighbouring
# point pairs along their common boundary and how many of them have normals within
# `boundary_angle` of each other, and merges the two segments when that share reaches
# `merge_ratio` (the paper's ratio of similar-normal boundary points to boundary points).
# Patches of one smooth surface meet along smooth boundaries and merge; a box's faces meet
# at a crease and stay apart. Merges are transitive, so a side cut into strips becomes one
# segment. Finally, segments under 60 points (rims where normals are blurred, specks of
# noise) are handed to the neighbouring large segments — our addition, not the paper's.
#
# The paper gives no threshold values. Ours were chosen on training scenes (seeds 100–109)
# and checked on seeds 110–129; the sweeps below show how the scores move around them.

# %% tags=["hide-input"]
import inspect
import warnings
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd
from IPython.display import display
from scipy.spatial.transform import Rotation

from repro import io, paths, plots, prose
from repro.data.scans import load_or_simulate
from repro.data.seeds import test_seeds, train_seeds
from repro.eval import segmentation as segscores
from repro.primitives import ObjectPrimitive
from repro.scene import SceneConfig, render_scan, single_object
from repro.segmentation import SegmentationConfig, SegmentationWarning, segment

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
warnings.simplefilter("ignore", SegmentationWarning)   # the notes stay in seg.warnings
cfg = SegmentationConfig()

# %% tags=["hide-output"]
# every setting of the segmentation (SegmentationConfig's defaults, the paper's where it gives one)
display(prose.table(pd.Series({k: str(v) for k, v in asdict(cfg).items()}, name="value").rename_axis("setting"),
                    name="tab-segmentation-settings", caption=(
    "Every setting of the segmentation, as `SegmentationConfig` holds it (the paper's value "
    "where the paper gives one; lengths in metres, angles in degrees).")))

# %% [markdown]
# ## Figure 5: step 1 and step 2 on a hexahedron, a cylinder and a sphere
#
# Noisy simulated Kinect V2 scans of one object each (the cylinder lies on its side so
# that its curved surface faces the sensor).

# %% mystnb={"figure": {"caption": "Paper's Figure 5, ours: the two steps of the surface segmentation on a box, a lying cylinder and a sphere, each scanned alone with noise. Top row: the step-1 segments (region growing on depth and normal continuity); bottom row: after step 2 (patches merged across boundaries that are not creases). One colour per segment; the colours carry no meaning across panels.", "name": "fig-5"}, "image": {"alt": "Six label images: step-1 and step-2 segments of a box, a lying cylinder and a sphere."}}
lying = Rotation.from_euler("y", 90, degrees=True).as_matrix()
turned = Rotation.from_euler("z", -5, degrees=True).as_matrix()
specs = [single_object(ObjectPrimitive.HEXAHEDRON, (0.20, 0.15, 0.12), turned),
         single_object(ObjectPrimitive.CYLINDER, (0.14, 0.14, 0.22), lying),
         single_object(ObjectPrimitive.SPHERE, (0.16, 0.16, 0.16))]
singles = [render_scan(s, SceneConfig(), np.random.default_rng(5)) for s in specs]
segs = [segment(s, cfg) for s in singles]
fig = plots.figure5(singles, segs)
fig.savefig(out / "fig5_segmentation.png", dpi=110)

# %% [markdown]
# As in the paper: step 1 cuts the cylinder's side and the sphere into patches and
# leaves the box's three faces whole; step 2 joins the patches and keeps the faces apart.
#
# ## Scores on the test scenes
#
# For every visible true surface of at least 100 pixels: its best segment (most of its
# pixels), the share of the surface in that segment (*coverage*) and the share of that
# segment on the surface (*purity*). A surface is **found** when coverage and purity both
# reach 80 %, **over-segmented** when it is split (coverage below 80 % and at least two
# segments holding 10 % or more), **under-segmented** when its best segment is mostly
# something else (purity below 80 %). An object is **separated** when one found object
# holds at least 90 % of its assigned pixels and is at least 90 % pure. The bottom 8 mm
# of every object is lost to the support band; `object_pixels_assigned` measures that.

# %% tags=["hide-input"]
test_scans = list(load_or_simulate(test_seeds(n_test_scenes), SceneConfig()))
summary, surfaces = segscores.evaluate_segmentation(test_scans, cfg, progress=True)
table = pd.DataFrame({
    "measure": ["visible surfaces (>= 100 px)", "found as one segment", "over-segmented", "under-segmented",
                "segments", "pixel-weighted purity", "objects", "objects separated", "object pixels assigned",
                f"surfaces with >= {segscores.MIN_INTERIOR} interior px", "of those, found as one segment"],
    "step 1": [summary["step1_surfaces"], summary["step1_found"], summary["step1_over_segmented"],
               summary["step1_under_segmented"], summary["step1_segments"], summary["step1_pixel_weighted_purity"],
               summary["step1_objects"], summary["step1_objects_separated"], summary["step1_object_pixels_assigned"],
               summary["step1_surfaces_interior"], summary["step1_found_interior"]],
    "step 2": [summary["surfaces"], summary["found"], summary["over_segmented"], summary["under_segmented"],
               summary["segments"], summary["pixel_weighted_purity"], summary["objects"],
               summary["objects_separated"], summary["object_pixels_assigned"],
               summary["surfaces_interior"], summary["found_interior"]],
    "target": ["", ">= 0.95", "", "", "", "", "", ">= 0.98", "", "", ""],
})
display(prose.table(prose.tidy(table.set_index("measure").rename(columns={"target": "our target"})),
                    name="tab-segmentation-scores", caption=(
    "The segmentation scored on the simulated test scenes, after step 1 (smooth regions) "
    "and after step 2 (regions merged into surfaces). Counts are numbers of surfaces, "
    "segments or objects; the other rows are shares of the count above them (0.95 = 95 %). "
    "*our target*: the share we aim for (surfaces found whole feed the network one surface "
    "at a time; a merged object spoils every later stage).")))
table.to_csv(out / "segmentation_scores.csv", index=False)
by_class = surfaces.groupby("surface_primitive").agg(surfaces=("found", "size"), found=("found", "mean"),
                                                      over=("over", "mean"), under=("under", "mean"))
display(prose.table(prose.tidy(by_class.rename_axis("surface primitive")), name="tab-segmentation-by-class",
                    caption=("Step 2 by surface primitive: *surfaces*, how many visible surfaces of the "
                             "kind the test scenes hold; *found*, *over*, *under*: the shares found "
                             "as one segment, split into several, and merged with another.")))
by_size = surfaces.groupby(pd.cut(surfaces.pixels, [100, 300, 1000, 3000, 1e6],
                                  labels=["101–300", "301–1000", "1001–3000", "over 3000"]),
                           observed=True).found.agg(["size", "mean"])
display(prose.table(prose.tidy(by_size.rename(columns={"size": "surfaces", "mean": "found"})
                               .rename_axis("pixels")), name="tab-segmentation-by-size", caption=(
    "Step 2 by the size of the surface in pixels: how many surfaces fall in each band and the "
    "share of them found as one segment.")))
by_interior = surfaces.groupby(pd.cut(surfaces.interior, [-1, 0, 10, 49, 200, 1e6],
                                      labels=["0", "1–10", "11–49", "50–200", "over 200"]),
                               observed=True).found.agg(["size", "mean"])
display(prose.table(prose.tidy(by_interior.rename(columns={"size": "surfaces", "mean": "found"})
                               .rename_axis("interior pixels")), name="tab-segmentation-by-interior", caption=(
    "Step 2 by the number of interior pixels of the surface (pixels whose neighbours all lie on "
    "the same surface): how many surfaces fall in each band and the share found as one segment.")))
missed = surfaces[~surfaces.found]
print(f"{len(missed)} surfaces missed; {int((missed.interior < segscores.MIN_INTERIOR).sum())} of them have "
      f"fewer than {segscores.MIN_INTERIOR} interior pixels")

# %% [markdown]
# The surfaces that are hardest to find are faces of boxes seen nearly edge-on. They
# pass the 100-pixel floor because they are long, but they are slivers one to three
# pixels wide: counted by *interior* pixels (those whose whole 3 × 3 neighbourhood lies on
# the surface) many have none or a few dozen. On a face inclined 80° or more to the view
# ray the sensor model (like a real time-of-flight camera) loses most returns, so many of
# the pixels that remain have no valid neighbour on their row or their column: the grid
# gives them no normal and no edge. Before the *lone-pixel* step those pixels stayed
# outside every object, and such faces were the bulk of the misses (the sweep below:
# without the lone-pixel links {glue:md}`sweep_knn0` of the surfaces are found on the
# tuning scenes, with them {glue:md}`sweep_knn`). Now each lone pixel takes its normal from its 8 nearest object candidates in
# 3-D (principal axes, as for an unorganized cloud) and is linked to them, so the scattered
# returns of an edge-on face hold together; this is our addition, not the paper's (a
# k-nearest-neighbour graph over all points, as PCL's region growing builds, has no lone
# points but costs several times our whole segmentation). The last rows of the table count the surfaces with at least 50
# interior pixels separately: they are found almost always, and what misses are left are
# mostly the thinnest slivers, whose few returns still split or join their neighbour.
# Our targets (the `our target` column: 95 % of the surfaces found as one segment, 98 % of
# the objects separated, so that the network sees whole surfaces and the fit whole
# objects) count every surface of 100 pixels or more: the "found as one segment" row.
#
# ## How the scores move with the thresholds
#
# One threshold at a time around our choice (dotted line), on training scenes only.

# %% mystnb={"figure": {"caption": "How the segmentation's scores on the tuning scenes move with each threshold, one at a time, the others at our choice (dotted line): visible surfaces found as one segment, over-segmented and under-segmented, in percent.", "name": "fig-sweeps"}, "image": {"alt": "Five line plots of segmentation scores against each threshold."}}
tune_scans = list(load_or_simulate(train_seeds(n_tune_scenes, start=100), SceneConfig()))
sweeps = {name: segscores.segmentation_sweep(tune_scans, name, values, cfg)
          for name, values in (("t_d", sweep_t_d), ("t_n", sweep_t_n), ("merge_ratio", sweep_merge_ratio),
                               ("boundary_angle", sweep_boundary_angle), ("lone_knn", sweep_lone_knn))}
fig = plots.sweeps(sweeps, {k: getattr(cfg, k) for k in sweeps})
fig.savefig(out / "segmentation_sweeps.png", dpi=110)
pd.concat(sweeps.values()).to_csv(out / "segmentation_sweeps.csv", index=False)
found_at = lambda name, v: sweeps[name].found[sweeps[name].value == v]  # noqa: E731
prose.glue(sweep_scenes=prose.num(n_tune_scenes),
           sweep_td=", ".join(f"{prose.pct(found_at('t_d', v).iloc[0])} at {100 * v:g} cm" for v in sweep_t_d),
           sweep_knn0=prose.pct(found_at("lone_knn", 0).iloc[0]) if 0 in sweep_lone_knn else "—",
           sweep_knn=prose.pct(found_at("lone_knn", cfg.lone_knn).iloc[0]) if cfg.lone_knn in sweep_lone_knn else "—")

# %% [markdown]
# Small $t_d$ breaks surfaces at depth noise and leaves the rims of objects as many tiny
# segments; at $t_d$ = 2 cm, the object split's own distance, every link inside an object
# may grow a segment. (On the {glue:md}`sweep_scenes` tuning scenes: {glue:md}`sweep_td`
# of the surfaces found; we took 1.5 cm, below the object split's distance.) Without the
# lone-pixel links
# (`lone_knn` = 0) the edge-on faces fall apart; 8 neighbours and more are alike. $t_n$
# matters little between 15° and 45°: a small one cuts more step-1 patches, and step 2
# mends them. The boundary angle is the sharpest control: below 15° the noisy normals of
# one surface disagree across its own patch borders and nothing merges, at 25° and above
# box faces start to merge through their blurred creases. The merge ratio matters little
# between 0.4 and 0.8.
#
# ## Real scans it has never seen
#
# The two Point Cloud Library scans (a Kinect-class sensor on a floor, a stereo camera
# on a table). Nothing was tuned on them.

# %% mystnb={"figure": {"caption": "The floor scan of the Point Cloud Library (a Kinect-class sensor): its colour image, the objects the split finds (one colour each) and their surface segments; the support plane is grey.", "name": "fig-seg-real-floor"}, "image": {"alt": "Floor scan with a milk carton, a jug and a bottle: colour image, objects and surface segments."}}
real_floor = io.load_scan(paths.data_dir() / "real" / "milk_cartoon_all_small_clorox.pcd")
seg_floor = segment(real_floor, cfg)
print(f"floor scan: {seg_floor.n_objects} objects found")
fig = plots.segmentation_overlay(real_floor, seg_floor)

# %% mystnb={"figure": {"caption": "The stereo scan of a mug on a table (Point Cloud Library): objects and surface segments as in the previous figure.", "name": "fig-seg-real-mug"}, "image": {"alt": "Stereo scan of a mug on a table: objects and surface segments."}}
real_mug = io.load_scan(paths.data_dir() / "real" / "table_scene_mug_stereo_textured.pcd")
seg_mug = segment(real_mug, cfg)
print(f"stereo scan of the mug: {seg_mug.n_objects} objects found")
fig = plots.segmentation_overlay(real_mug, seg_mug)

# %% [markdown]
# On the floor scan the milk carton, the Clorox jug and the detergent bottle come out as
# separate objects with their main faces as segments; small clusters along the top border
# (furniture at the edge of the view) are objects too, as nothing tells them apart from
# desk objects. On the stereo scan the mug separates from the table; the handle is a
# segment of its own. Stereo depth is much noisier than a Kinect's, which shows as ragged
# segment borders.

# %% [markdown]
# ## Objects that touch (beyond the paper)
#
# Euclidean clustering separates objects only where there is a gap between them. The
# paper's test scenes had gaps (its Sec. 4.1: no object touching another), and so do
# ours above. Real table tops do not: boxes stand on boxes, a can stands against a box.
# We measure the split on two kinds of data it was never tuned on:
#
# * **real recordings**: the test split of mOSD (modified Object Segmentation Database,
#   Richtsfeld et al. 2012, re-annotated by Alexandrov): first-generation Kinect
#   table tops with every point labelled by object, in six groups (boxes, stacked
#   boxes, occluded objects, cylindric objects, mixed and complex scenes). A labelled
#   object part is **found whole** when one estimated object holds at least 80 % of its
#   points and at most 20 % of that estimate belongs to other objects or the table;
#   *over-segmented* when it is split over several estimates, *under-segmented* when its
#   estimate is mostly something else; the *weighted overlap* is the size-weighted
#   intersection over union with its best estimate (the measure of the OSD literature).
# * **simulated contact scenes** (`repro.contact`): stacks of two boxes, rows of touching
#   boxes and cans, single objects, settled under pybullet physics, with the Kinect V2
#   model and exact ground truth.
#
# Beside Euclidean clustering (the paper's split) stands our **convexity split**
# (`SegmentationConfig(object_split="convexity")`, `repro.object_split`): the step-1
# segments are joined into objects only across convex or smooth connections, measured
# locally where two segments meet (the idea of Stein et al.'s LCCP, with the paper's
# step-1 segments in place of supervoxels). Its two settings were chosen on the mOSD
# learn split and on contact scenes of a training seed range; the test split and the
# contact test scenes only report. A connection is measured on the points of each segment
# within {glue:md}`convex_radius_cm` cm of the middle of their shared boundary; where one
# of the two holds fewer than {glue:md}`convex_min_band` points there, it cannot be
# measured and joins (the split errs towards whole objects). That minimum was three times
# larger until the tuning contact scenes showed a cylinder's top joined to the front of
# the box behind it through a band just short of it; at the present value boxes and cans
# side by side are found whole more often there, with the mOSD learn split and the
# simulated scenes of the paper's kind unchanged.
#
# Third, the convexity split **with stack cuts** (`object_split="convexity+stacks"`,
# `repro.object_split.stacked_groups`). Where a box stands on another, step 1 often grows
# one piece over both (their fronts nearly continue each other; at the seam the depth step
# and the change of normal are within the noise of a flat face), and no judgment of
# connections between pieces can cut inside a piece. But the stack leaves a concave
# connection inside the merged object, between a face that looks up (the lower box's top)
# and a piece rising above it: at that top's height every piece of the object with enough
# points above and below is cut, and the pieces are joined again as before, except across
# that height. Two faces that both look up, one higher than the other by more than the
# margin (an upper box's top beside the lower box's), are never joined directly: at the
# occlusion edge between them the normals are too ragged to judge, and often made the
# connection look convex; the lower face is then a contact as well. A contact holds even
# where no piece needs cutting (the boxes' faces already apart, joined only across the
# contact's height). Where only a thin strip of the lower box's top shows, one step-1
# piece often covers both boxes' fronts; the strip then meets that piece convexly at its
# front edge and concavely at its back edge, and the connection judged as a whole looks
# convex. Pixel by pixel the back edge still shows, since the wall's point of each pair
# there lies above the strip's; so a face that looks up is also a contact where a wall
# (normals within the same angle of horizontal) rises from it by more than
# {glue:md}`stack_rise_mm` mm along at least {glue:md}`stack_rising_pairs` boundary pairs,
# steeply (the wall's points there have normals within {glue:md}`stack_wall_angle` degrees
# of horizontal; a sphere's side also rises above its cap, but slopes), and the wall reaches
# {glue:md}`stack_wall_height_cm` cm above the face (along an object's own rim, noise alone
# makes a tenth or more of the pairs rise by that many millimetres, but the rim reaches
# only millimetres above the face).
# Its settings (a face "looks up" within {glue:md}`stack_face_angle`
# degrees; {glue:md}`stack_margin_cm` cm of height; a piece is cut with
# {glue:md}`stack_min_points` points below the contact and {glue:md}`stack_min_above`
# above; the rising wall) were chosen on contact scenes of the tuning seed range: the first
# three on 20 of them, checked on 40 more; the rest on the first 40, checked on the next 40
# and on the mOSD learn split (the docstring of `stacked_groups` has the counts), the
# simulated scenes of the paper's kind unchanged to the bit. These cuts were tuned on
# simulated scenes; the mOSD learn split only checked them (it ruled out a rising wall of 4
# pairs or of 1 mm, either of which cut a cylindric object there). On the learn split
# the split with them finds {glue:md}`split_learn_s` of the objects whole (without:
# {glue:md}`split_learn_c`). It is the default of the command line (`repro segment` and `repro
# approximate`; `--split convexity` leaves the stack cuts out, `--split euclidean` gives
# the paper's), since a user's scans are real table tops; chapters 3 to 8 reproduce the
# paper and keep its split.

# %% tags=["hide-input"]
from repro.contact import simulate_contact
from repro.data import mosd
from repro.data.seeds import CONTACT_TEST
from repro.eval.objects import chosen_setting, evaluate_split, side_by_side, split_table, sweep_split
from repro.object_split import stacked_groups
from repro.plots_split import crop_to, split_examples, split_rates
from repro.real_training import REAL_SCAN_BAND

splits = {"Euclidean clustering (paper)": cfg, "convexity split (ours)": SegmentationConfig(object_split="convexity"),
          "convexity split with stack cuts (ours)": SegmentationConfig(object_split="convexity+stacks")}
part_owner = lambda label: label // 10                    # noqa: E731  (mOSD: parts of one object)
STACKS = "convexity split with stack cuts (ours)"
BAND = "convexity split with stack cuts, support band from the learn split (ours)"
real_rows = []
for split in ("learn", "test"):
    names = mosd.scenes(split)[:mosd_scenes or None]
    scans = [mosd.load(n) for n in names]
    if split == "learn":                 # the support band for recordings, chosen here only
        band_sweep = sweep_split(scans, splits[STACKS], "plane_distance", real_bands, owner=part_owner)
        real_band = chosen_setting(band_sweep, "plane_distance")
        real_splits = {**splits, BAND: replace(splits[STACKS], plane_distance=real_band)}
    for method, c in real_splits.items():
        t = split_table(evaluate_split(scans, c, owner=part_owner))
        real_rows.append(t.assign(split=split, method=method))
object_split_real = pd.concat(real_rows, ignore_index=True)[
    ["split", "method", "group", "objects", "found_whole", "over_segmented", "under_segmented", "weighted_overlap"]]
object_split_real.to_csv(out / "object_split_real.csv", index=False)
test_table = object_split_real[object_split_real.split == "test"]
groups = [g for g in ("boxes", "stacked boxes", "occluded", "cylindric", "mixed", "complex", "all")
          if g in set(test_table.group)]
short = dict(zip(real_splits, ("Euclidean (paper)", "convexity (ours)", "+ stack cuts (ours)", "+ band (ours)")))
display(prose.table(side_by_side(test_table[test_table.method.isin(list(splits))], order=groups, labels=short),
                    name="tab-split-real", caption=(
    "The three object splits on the real mOSD test recordings, by scene group: Euclidean "
    "clustering (the paper's), our convexity split, and the convexity split with stack cuts "
    "(*+ stack cuts*). *objects*: the "
    "labelled objects of the group; *found whole*: the share that one estimated object covers "
    "(at least 80 % of its points, at most 20 % of the estimate from other labels); *under-"
    "segmented*: the share merged with another object. Every column, over-segmentation and the "
    "weighted overlap included, for every split and both halves of mOSD: `results/object_split_real.csv`.")))

# %% mystnb={"figure": {"caption": "The object split on the real mOSD test recordings: the share of labelled objects found whole, by scene group, for Euclidean clustering (the paper's split) and our convexity split, without and with stack cuts, and with the stack cuts and the support band chosen on the learn split.", "name": "fig-split-real"}, "image": {"alt": "Grouped bar chart of objects found whole per mOSD scene group for the four object splits."}}
fig = split_rates(test_table, groups, list(real_splits), "mOSD test split: objects found whole, by scene group")
fig.savefig(out / "object_split_real.png", dpi=110)

# %% [markdown]
# **The support band on recordings.** The desk's band (points within
# {glue:md}`band_default_mm` mm of the support plane are the desk) was chosen on simulated
# Kinect V2 scans. On the first-generation Kinect of mOSD it swallows much of objects that
# stand barely higher: on the learn split, about half of the objects the convexity split
# misses are flat ones, under about 1.5 cm tall, whose points lie partly or wholly in the
# band. We therefore tried
# narrower and wider bands on the learn split only ({numref}`tab-split-bands`) and took
# the one that finds most of its objects whole, the widest of equally good ones: a
# narrower band lets the desk's noise in, where it is dropped as specks or, worse, bridges
# neighbouring objects (the under-segmentation column).

# %% tags=["hide-input"]
band_sweep.to_csv(out / "object_split_bands.csv", index=False)
band_all = band_sweep[band_sweep.group == "all"].set_index("plane_distance")
display(prose.table(prose.tidy(pd.DataFrame({
    "objects": band_all.objects.astype(int).to_numpy(),
    "found whole": band_all.found_whole.map(prose.pct).to_numpy(),
    "over-segmented": band_all.over_segmented.map(prose.pct).to_numpy(),
    "under-segmented": band_all.under_segmented.map(prose.pct).to_numpy()},
    index=pd.Index([f"{1000 * b:g} mm" for b in band_all.index], name="support band"))),
    name="tab-split-bands", caption=(
    "The convexity split with stack cuts on the mOSD learn split (the only data the band was "
    "chosen on) for support bands from narrow to wide; every group's rows: "
    "`results/object_split_bands.csv`.")))
display(prose.table(side_by_side(test_table[test_table.method.isin([STACKS, BAND])], order=groups, labels=short),
                    name="tab-split-real-band", caption=(
    "The mOSD test split, scored only: the convexity split with stack cuts at the support band of "
    "the simulated scans (*+ stack cuts*) and at the band chosen on the learn split (*+ band*).")))

# %% tags=["hide-input"]

contact_scans = [simulate_contact(s) for s in CONTACT_TEST.seeds(n_contact_scenes)]
contact_rows = [split_table(evaluate_split(contact_scans, c), by="kind").assign(method=m) for m, c in splits.items()]
object_split_contact = pd.concat(contact_rows, ignore_index=True)[
    ["method", "kind", "objects", "found_whole", "over_segmented", "under_segmented", "weighted_overlap"]]
object_split_contact.to_csv(out / "object_split_contact.csv", index=False)
display(prose.table(side_by_side(object_split_contact, by="kind", labels=short), name="tab-split-contact", caption=(
    "The three object splits on simulated scenes whose objects touch, by kind of contact; the "
    "columns as in the previous table (all columns: `results/object_split_contact.csv`).")))

# %% mystnb={"figure": {"caption": "The first three simulated contact test scenes that hold a stack (chosen by their content, not by how the splits fare), cropped to the objects: the scan's colour image, then the objects of Euclidean clustering and of the convexity split without and with stack cuts (one colour per estimated object).", "name": "fig-split-contact"}, "image": {"alt": "Rows of simulated contact scenes: colour image and the object labels of the three splits."}}
with_stack = [s for s in contact_scans if "stack" in s.meta["kinds"]][:3]
rows = []
for scan in with_stack:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        labels = [segment(scan, c).object_label for c in splits.values()]
    crop = crop_to(scan.labels["object_id"] >= 0, margin=8)
    rows.append((f"seed {scan.meta['seed']}", scan.rgb[crop], *(lab[crop] for lab in labels)))
if rows:                                 # (the smoke profile's two scenes may hold no stack)
    fig = split_examples(rows, titles=("colour", "Euclidean clustering", "convexity split", "with stack cuts"))
    fig.savefig(out / "object_split_contact_examples.png", dpi=90)

# %% tags=["hide-input"]
no_contact = []
for method, c in splits.items():       # the paper's split was scored on these scenes above (summary)
    s = summary if c == cfg else segscores.evaluate_segmentation(test_scans, c)[0]
    no_contact.append({"method": method, "objects": s["objects"], "objects_separated": s["objects_separated"],
                       "surfaces": s["surfaces"], "surfaces_found_whole": s["found"]})
object_split_no_contact = pd.DataFrame(no_contact)
object_split_no_contact.to_csv(out / "object_split_no_contact.csv", index=False)
nc = object_split_no_contact.set_index("method")
display(prose.table(prose.tidy(nc.assign(**{c: nc[c].map(prose.pct) for c in ("objects_separated", "surfaces_found_whole")})
    .rename(columns={"objects_separated": "objects separated", "surfaces_found_whole": "surfaces found whole"})),
    name="tab-split-no-contact", caption=(
    "The three object splits on the simulated test scenes of the section above (the paper's scenes: "
    "no object touches another). *objects separated*: the share of objects that one found object "
    "holds (at least 90 % of its assigned pixels, at least 90 % pure); *surfaces found whole*: the "
    "share of visible surfaces found as one segment after step 2.")))

# %% tags=["hide-input"]
def rate(table, method, group, col="found_whole", key="group"):
    row = table[(table.method == method) & (table[key] == group)]
    return float(row[col].iloc[0]) if len(row) else float("nan")


E, C, S = splits
unseparated = (1 - nc.objects_separated) * nc.objects       # objects not separated, per split
real_learn = object_split_real[object_split_real.split == "learn"]
rates = {}
for m, method in (("e", E), ("c", C), ("s", S)):       # every split's rates, by the same names
    rates.update({f"split_test_{m}": rate(test_table, method, "all"),
                  f"split_test_under_{m}": rate(test_table, method, "all", "under_segmented"),
                  f"split_learn_{m}": rate(real_learn, method, "all"),
                  **{f"split_{short}_{m}": rate(test_table, method, group) for short, group in (
                      ("stacked", "stacked boxes"), ("mixed", "mixed"), ("complex", "complex"),
                      ("cyl", "cylindric"), ("boxes", "boxes"))},
                  **{f"split_contact{short}_{m}": rate(object_split_contact, method, kind, key="kind")
                     for short, kind in (("", "all"), ("_stack", "stack"), ("_aligned", "aligned row"),
                                         ("_side", "side by side"))}})
stack_defaults = inspect.signature(stacked_groups).parameters       # the stack cuts' settings
prose.glue(
    convex_radius_cm=prose.num(100 * SegmentationConfig().convex_radius),
    convex_min_band=prose.num(stack_defaults["min_band"].default),
    stack_face_angle=prose.num(stack_defaults["face_angle"].default),
    stack_margin_cm=prose.num(100 * stack_defaults["margin"].default),
    stack_min_points=prose.num(SegmentationConfig().min_segment_points),   # passed as min_piece
    stack_min_above=prose.num(stack_defaults["min_above"].default),
    stack_rising_pairs=prose.num(stack_defaults["rising_pairs"].default),
    stack_rise_mm=prose.num(1000 * stack_defaults["rise"].default),
    stack_wall_angle=prose.num(stack_defaults["wall_angle"].default),
    stack_wall_height_cm=prose.num(100 * stack_defaults["wall_height"].default),
    **{k: prose.pct(v) for k, v in rates.items()},
    split_contact_scenes=prose.num(len(contact_scans)),
    **{f"split_{what}_{m}": prose.pct(float(nc.loc[method, col]))
       for m, method in (("e", E), ("c", C), ("s", S))
       for what, col in (("sep", "objects_separated"), ("surf", "surfaces_found_whole"))},
    split_unseparated_more=prose.num(unseparated[C] - unseparated[E]),
    split_unseparated_more_s=prose.num(unseparated[S] - unseparated[E]),
    band_default_mm=f"{1000 * SegmentationConfig().plane_distance:g}",
    band_chosen_mm=f"{1000 * real_band:g}",
    band_same=("the band this sweep chooses" if real_band == REAL_SCAN_BAND else
               f"{1000 * REAL_SCAN_BAND:g} mm, not this run's choice: the sweep moved"),
    split_test_b=prose.pct(rate(test_table, BAND, "all")),
    split_test_under_b=prose.pct(rate(test_table, BAND, "all", "under_segmented")),
    split_learn_b=prose.pct(rate(real_learn, BAND, "all")),
    split_groups_met_b=prose.num(sum(rate(test_table, BAND, g) >= 0.9 for g in (
        "boxes", "stacked boxes", "occluded", "cylindric", "mixed"))),
    split_under_met_b=("within the target" if rate(test_table, BAND, "all", "under_segmented") <= 0.05
                       else "above the target"),
    **{f"split_{short}_b": prose.pct(rate(test_table, BAND, group)) for short, group in (
        ("stacked", "stacked boxes"), ("mixed", "mixed"), ("complex", "complex"), ("cyl", "cylindric"),
        ("boxes", "boxes"), ("occluded", "occluded"))})

# %% [markdown]
# On the real test split Euclidean clustering finds {glue:md}`split_test_e` of the
# labelled objects whole and puts {glue:md}`split_test_under_e` into estimates that are
# mostly something else; the convexity split finds {glue:md}`split_test_c` whole
# ({glue:md}`split_learn_c` on the learn split it was chosen on) with
# {glue:md}`split_test_under_c` under-segmented. Boxes with gaps were never the problem
# ({glue:md}`split_boxes_c`); the gain is in the mixed ({glue:md}`split_mixed_c`),
# complex ({glue:md}`split_complex_c`) and cylindric ({glue:md}`split_cyl_c`) scenes. The
# stacked boxes of the test split are still hard for it ({glue:md}`split_stacked_e` with
# Euclidean clustering, {glue:md}`split_stacked_c` with ours): towers of three boxes and
# boxes standing flush in a row, whose faces continue each other in one plane, so that
# no geometric cue separates them (colour would). With the stack cuts the split finds
# {glue:md}`split_test_s` whole ({glue:md}`split_learn_s` on the learn split),
# {glue:md}`split_test_under_s` under-segmented; stacked boxes
# {glue:md}`split_stacked_s`, mixed scenes {glue:md}`split_mixed_s`, complex ones
# {glue:md}`split_complex_s`.
#
# With the support band chosen on the learn split ({glue:md}`band_chosen_mm` mm in place
# of {glue:md}`band_default_mm` mm, {numref}`tab-split-bands`) the split with stack cuts
# finds {glue:md}`split_learn_b` of the learn split's objects whole and
# {glue:md}`split_test_b` of the test split's ({numref}`tab-split-real-band`), with
# {glue:md}`split_test_under_b` under-segmented: boxes {glue:md}`split_boxes_b`, stacked
# boxes {glue:md}`split_stacked_b`, occluded {glue:md}`split_occluded_b`, cylindric
# {glue:md}`split_cyl_b`, mixed {glue:md}`split_mixed_b`, complex
# {glue:md}`split_complex_b`. Our targets (90 % in every group but the complex scenes, at
# most 5 % under-segmented) are met in {glue:md}`split_groups_met_b` of the five groups,
# and under-segmentation is {glue:md}`split_under_met_b`. It is what `repro segment` and `repro approximate` run on
# recordings by default (`repro.real_training.REAL_SCAN_BAND`, {glue:md}`band_same`; their
# option `--support-band` sets another): chapter 9 trains its network for recordings on
# segments cut at it and scores the methods at both bands. A noisier sensor than the first
# Kinect would let its desk into the objects at so narrow a band; simulated scans keep
# {glue:md}`band_default_mm` mm.
#
# On the {glue:md}`split_contact_scenes` simulated contact test scenes the convexity
# split finds {glue:md}`split_contact_c` of the objects whole against Euclidean
# clustering's {glue:md}`split_contact_e`; stacks ({glue:md}`split_contact_stack_c`) and
# aligned rows ({glue:md}`split_contact_aligned_c`) are where it merges: a box set back
# only millimetres on another, or boxes flush in a row, leave the paper's step 1 one
# surface across both objects, and a judgment of connections never cuts a surface. On the
# tuning scenes most of the stacked boxes that it merged had such a piece. (Cutting the
# pieces finer, with a step-1 normal threshold of 10 to 20 degrees for the split alone,
# made it worse there: the seam's normal change and depth step lie within a flat face's
# noise, so more pieces meant more connections to misjudge.) The stack cuts cut those
# pieces and keep an upper box's top apart from the lower box's ({numref}`fig-split-contact`):
# with them the split finds {glue:md}`split_contact_s` of the contact
# objects whole, stacks {glue:md}`split_contact_stack_s`, aligned rows
# {glue:md}`split_contact_aligned_s`, rows that are not aligned
# {glue:md}`split_contact_side_s` (without: {glue:md}`split_contact_side_c`). By
# construction they cannot cut boxes flush in a row (no face looks up between them) or a
# stack whose lower box's top is hidden (an upper box as wide as the lower one, or a
# camera too low to see it).
#
# On the paper's own test scenes, where nothing touches ({numref}`tab-split-no-contact`),
# the convexity split finds {glue:md}`split_surf_c` of the surfaces whole (Euclidean
# clustering: {glue:md}`split_surf_e`) and separates {glue:md}`split_sep_c` of the objects
# (Euclidean clustering: {glue:md}`split_sep_e`), a difference of
# {glue:md}`split_unseparated_more` object(s); with the stack cuts {glue:md}`split_surf_s`
# of the surfaces whole and {glue:md}`split_sep_s` of the objects separated
# ({glue:md}`split_unseparated_more_s` more than Euclidean clustering loses). The split only ever cuts Euclidean
# clusters further, so an object it loses has lost a part of itself to a separate estimate.
#
# Some hard cases of the real test split, side by side (colour: the recording's own
# image; then each split's objects, one colour each):

# %% mystnb={"figure": {"caption": "Hard cases of the real mOSD test split, one scene a row: the recording's colour image, then the objects of Euclidean clustering, of the convexity split and of the convexity split with stack cuts (one colour per estimated object; white: support and background; below each panel the number of objects found).", "name": "fig-split-examples"}, "image": {"alt": "Rows of mOSD scenes: colour image and the object labels of the three splits."}}
hard = ["test17", "test19", "test44", "test50", "test60"]
hard = [n for n in hard if n in mosd.scenes("test")][:mosd_scenes or None] or mosd.scenes("test")[:2]
rows = []
for name in hard:
    scan = mosd.load(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        labels = [segment(scan, c).object_label for c in splits.values()]
    if not scan.organized:
        continue
    rows.append((name, mosd.thumbnail(name), *labels))
fig = split_examples(rows, titles=("colour", "Euclidean clustering", "convexity split", "with stack cuts"))
fig.savefig(out / "object_split_examples.png", dpi=90)


# %% tags=["hide-input"] mystnb={"figure": {"caption": "PCL's stereo scan of a mug: the colour image, then the objects of Euclidean clustering and of the convexity split without and with stack cuts (one colour per estimated object), cropped to the objects.", "name": "fig-split-mug"}, "image": {"alt": "A mug that Euclidean clustering keeps as one object and the convexity split cuts into rim, wall and handle."}}
mug = io.load_scan(paths.data_dir() / "real" / "table_scene_mug_stereo_textured.pcd")
with warnings.catch_warnings():
    warnings.simplefilter("ignore", SegmentationWarning)
    mug_labels = [segment(mug, c).object_label for c in splits.values()]
whole = mug_labels[0] == np.bincount(mug_labels[0][mug_labels[0] >= 0]).argmax()     # the mug, to Euclidean clustering
n_parts = [int((np.bincount(lab[whole & (lab >= 0)]) >= 0.05 * whole.sum()).sum()) for lab in mug_labels[1:]]
prose.glue(mug_parts=prose.num(n_parts[0]), mug_parts_s=prose.num(n_parts[1]))
crop = crop_to(mug_labels[0] >= 0, margin=10)
fig = split_examples([("PCL mug (stereo)", mug.rgb[crop], *(lab[crop] for lab in mug_labels))],
                     titles=("colour", "Euclidean clustering", "convexity split", "with stack cuts"))

# %% [markdown]
# Where the convexity split cuts what Euclidean clustering keeps whole: PCL's stereo scan
# of a mug (chapter 4 approximates it), above. Seen from above, the mug's rim and inside,
# its outer wall and its handle meet along connections that the split judges concave:
# it makes {glue:md}`mug_parts` objects (each with at least 5 % of the mug's points) of
# what Euclidean clustering keeps as one ({glue:md}`mug_parts_s` with the stack cuts). A handle meets its mug concavely by its shape,
# and this scan's stereo noise blurs the rim. The mug is outside everything the split was
# tuned on; `repro approximate --split euclidean` keeps such an object whole.
