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
# # Grasp parameters by the paper's rules (Figure 3, Figure 9 c)

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
figure_scenes = 3        # test scenes drawn as Figure 9 (c)
max_opening = 0.115      # the JACO2 hand: 12.0 cm measured in chapter 7, less 5 mm clearance
n_train_scenes = 150     # the network of chapter 3 (loaded from the cache)
n_val_scenes = 60
epochs = 5
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "figure_scenes": 1,
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
    },
}

# %% [markdown]
# The paper (Sec. 2.3) derives the grasp from the fitted primitive by three rules, with no
# learning and no object model:
#
# * **approach position**: the centroid of a surface (Figure 3 a);
# * **approach direction**: the surface normal there, into the object (Figure 3 b);
# * **roll**, the direction along which the fingers close (Figure 3 c):
#   1. on a *cylindrical surface*, perpendicular to the cylinder's axis (c-1);
#   2. on a surface that *touches the desk*, parallel to the desk, so no finger has to
#      pass under the object (c-2);
#   3. otherwise, along the direction of *minimum opening width* (c-3); where several
#      directions tie (every direction on a sphere), the one most parallel to the desk.
#
# `repro.grasp` applies them to every approachable surface of the fitted primitive (the
# bottom is on the desk), for curved surfaces at the centroid of the part the sensor sees.
# Each grasp carries the opening width it needs; wider than the gripper's maximum means
# infeasible. Candidates are ranked: feasible first, then the more the approach comes from
# above (the paper's Figure 12 shows side approaches to low objects hitting the desk),
# then the narrower.

# %% tags=["hide-input"]
from pathlib import Path

import numpy as np
import pandas as pd
from IPython.display import display
from scipy.spatial.transform import Rotation

from repro import network, paths, plots, plots_grasping, prose
from repro.data.scans import load_or_simulate
from repro.data.seeds import test_seeds
from repro.data.segments import DataConfig
from repro.fitting import fit_primitive
from repro.grasp import GraspConfig, grasps, rule_name
from repro.pipeline import PipelineConfig, approximate
from repro.primitives import ObjectPrimitive as OP
from repro.scene import SceneConfig, render_scan, single_object
from repro.segmentation import segment
from repro.training import train_or_load

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
gcfg = GraspConfig(max_opening=max_opening)

# %% [markdown]
# ## The rules on canonical poses
#
# Five objects, each scanned alone (noise on), segmented and fitted with its true
# primitive; every candidate grasp is drawn (thick: the best ranked): the arrow is the
# approach, the teal bar the closing direction and width.

# %% tags=["hide-input"]
lying = Rotation.from_euler("yz", [90, 30], degrees=True).as_matrix()   # laid down, then turned
yaw = Rotation.from_euler("z", 30, degrees=True).as_matrix()
canon = [("standing cylinder", OP.CYLINDER, (0.10, 0.10, 0.15), None),
         ("lying cylinder", OP.CYLINDER, (0.10, 0.10, 0.22), lying),
         ("flat box", OP.HEXAHEDRON, (0.22, 0.12, 0.06), yaw),
         ("tall box", OP.HEXAHEDRON, (0.12, 0.09, 0.17), yaw),
         ("sphere", OP.SPHERE, (0.14, 0.14, 0.14), None)]
cases, rows = [], []
for title, prim, ext, R in canon:
    spec = single_object(prim, ext, R, eye=(0.5, -0.4, 0.8))
    scan = render_scan(spec, SceneConfig(), np.random.default_rng(1))
    seg = segment(scan)
    m = seg.object_label == 0
    fit = fit_primitive(prim, scan.points[m], seg.plane, seg.normals[m])
    gs = grasps(fit, seg.plane, scan.points[m], gcfg)
    cases.append((title, fit, gs, scan.T_world_camera))
    for rank, g in enumerate(gs):
        rows.append({"object": title, "rank": rank + 1, "surface": g.surface, "rule": g.rule,
                     "width (cm)": round(100 * g.width, 1), "from above": round(g.from_above, 2),
                     "feasible": g.feasible})
table = pd.DataFrame(rows)
table.to_csv(out / "grasp_rules.csv", index=False)

# %% mystnb={"figure": {"caption": "The paper's grasp rules (its Figure 3) on five canonical objects, each scanned alone and fitted with its true primitive. Every candidate grasp is drawn: an arrow for the approach, ending at the approach position on the surface, and a teal bar for the closing direction, as long as the opening the grasp needs; the best-ranked candidate is the thick orange arrow. The fitted surface is sampled as points in the primitive's colour.", "name": "fig-grasp-rules"}, "image": {"alt": "Five 3-D panels: a standing and a lying cylinder, a flat and a tall box and a sphere, each with its candidate approach arrows and closing bars."}}
fig = plots_grasping.grasp_rules(cases)
fig.savefig(out / "grasp_rules.png", dpi=110)

# %% [markdown]
# The candidates, best first per object (the full listing is in `results/grasp_rules.csv`):

# %% tags=["hide-input"]
flat = table[table.object == "flat box"].iloc[0]
prose.glue(flat_box=(f"and at {flat['width (cm)']:.1f} cm it fits the hand's {100 * max_opening:.1f} cm"
                     if flat.feasible else
                     f"but at {flat['width (cm)']:.1f} cm it needs more than the hand's usable "
                     f"{100 * max_opening:.1f} cm, so none of the flat box's grasps is feasible"))
display(prose.table(table.assign(rule=table.rule.map(rule_name), **{
    "from above": table["from above"] + 0.0, "feasible": table.feasible.map({True: "yes", False: "no"})})
    .set_index(["object", "rank"]), name="tab-grasp-candidates", caption=(
    "Every candidate grasp of the five objects, best first: *surface*, the fitted surface it "
    "approaches; *rule*, which of the paper's rules set the closing direction; *width*, the "
    "opening the grasp needs; *from above*, the cosine between the approach and straight down "
    "(1 from above, 0 from the side); *feasible*, whether the width fits the hand's opening.")))

# %% [markdown]
# What to look for: the standing cylinder's top disk is approached from straight above
# and closed across its diameter (c-3); its side closes perpendicular to the axis (c-1).
# The lying cylinder's side is approached from above and closed across the axis; its end
# disks touch the desk and close parallel to it (c-2). The flat box's best candidate is
# from the top across its short edge, {glue:md}`flat_box`; its four sides touch the desk
# and close parallel to it. The sphere has one candidate: its visible cap, closed across
# a diameter.
#
# ## Figure 9 (c): grasp parameters on the test scenes
#
# The best-ranked grasp of every object on the three scenes of chapter 4's Figure 9 (a, b).
# Most of them are grey: the test scenes draw objects from the paper's whole size range
# (chapter 1), and most of those are wider than the hand's opening in every direction the
# rules offer, so even their best candidate is infeasible. Chapter 7 grasps objects drawn
# from the part of the range that fits the hand.

# %%
net, _, _ = train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                          network.TrainConfig(epochs=epochs))
scans = list(load_or_simulate(test_seeds(figure_scenes)))
results = [approximate(s, net, PipelineConfig(grasp=gcfg)) for s in scans]

# %% mystnb={"figure": {"caption": "Paper's Figure 9 (c), ours: the best-ranked grasp of every object in the three test scenes (cut to the objects). Yellow arrow: the approach, ending at the approach position; cyan bar: the closing direction and the width the grasp needs; grey arrow and bar: the best candidate is still wider than the hand opens, so the object would not be attempted.", "name": "fig-9c"}, "image": {"alt": "Three desk scenes with approach arrows and closing bars drawn on each object, most of them grey."}}
fig = plots.figure9(scans, results, panels="c")
fig.savefig(out / "fig9_grasps.png", dpi=100)

# %% tags=["hide-input"]
best = pd.DataFrame([{"scene": i, "object": o.object_label, "primitive": o.primitive.label,
                      "surface": o.grasps[0].surface, "rule": o.grasps[0].rule,
                      "width (cm)": round(100 * o.grasps[0].width, 1), "feasible": o.grasps[0].feasible}
                     for i, r in enumerate(results) for o in r.objects if o.grasps])
best["rule"] = best.rule.map(rule_name)
display(prose.table(prose.tidy(best.groupby(["primitive", "rule"]).agg(
    objects=("feasible", "size"), feasible=("feasible", "sum"),
    **{"median width (cm)": ("width (cm)", "median")}), 1), name="tab-best-grasps", caption=(
    "The best-ranked grasps of the figure's objects, counted by object primitive and by the rule "
    "that set the closing direction: *objects*, how many; *feasible*, how many of those fit the "
    "hand's opening; *median width*, the median opening they need.")))

# %% [markdown]
# The grasping experiment (chapter 7) executes these grasps with a simulated Kinova JACO2
# and counts how many lift the object.
