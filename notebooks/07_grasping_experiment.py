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
# # The grasping experiment (Figures 10, 11 and 12)

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_per_primitive = 30     # the paper's 30 scenes per object primitive
n_train_scenes = 150     # the network of chapter 3 (loaded from the cache)
n_val_scenes = 60
epochs = 5
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_per_primitive": 1,
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
    },
}

# %% [markdown]
# The paper closes with a simulated grasping experiment (Sec. 4.3): a Kinova JACO2 arm on
# a desk, an Intel SR300 depth sensor, MoveIt for the motions, Gazebo for the physics,
# one object on the desk per scene and 30 scenes per object primitive. It reports grasp
# success of {glue:md}`paper11_hexahedron` (hexahedron), {glue:md}`paper11_cylinder`
# (cylinder) and {glue:md}`paper11_sphere` (sphere), and names two
# causes of failure: approach directions that make the arm hit the desk on low objects
# (its Figure 12 A/B) and size over-estimates that exceed the hand's opening.
#
# We rebuild it in pybullet (`repro.sim`):
#
# * **Robot** (`repro.sim.robot`): the JACO2 j2s6s200 (six joints, two fingers) from the
#   PyPI package `example-robot-data`. Its URDF fixes the finger joints; we load a copy
#   with them made revolute (proximal 0–1.51 rad, tip 0–2 rad, the limits the file gives)
#   and drive them by position control with bounded torque. The arm stands on the desk
#   50 cm behind the object (Figure 10's layout).
# * **Sensor**: an SR300-like camera, 640 × 480 pixels, 68° × 54°, returns between 0.2
#   and 1.5 m, looking over the arm's shoulder at the desk. Its noise is the Kinect V2
#   model of chapter 1 with the SR300's range limits (we know of no published SR300 model
#   of the same kind; at the 0.8 m used here both sensors are specified at a few mm).
#   The scan shows the desk and the object; the arm waits outside the field of view.
# * **Perception**: `repro.pipeline.approximate` — the whole method of chapters 2 to 5
#   with the network of chapter 3, trained on Kinect V2 scenes only.
# * **Motion** (`repro.sim.planning`, `repro.sim.trial`): inverse kinematics (damped
#   least squares on pybullet's Jacobian, inside the JACO2's joint limits) to a pre-grasp
#   pose 10 cm back along the approach line; a collision-free joint path to it by OMPL's
#   RRTConnect (the planner MoveIt uses by default) with pybullet distance queries as the
#   validity check; then, under physics, a straight approach, the fingers closed, a 15 cm
#   lift and 2 s of holding.
# * **Success**: after the hold the object's lowest point is at least 10 cm above the
#   desk and the fingers still touch it. The lowest point comes from the object's own
#   shape in its pose then (a primitive's geometry, a mesh's lowest vertex), not from
#   pybullet's bounding box: that box is conservative for a tilted cylinder or a mesh and
#   reached up to 3 cm below the desk under a resting object, which counted some objects
#   held 11–13 cm up as slipped (it did in earlier runs of this book).
#
# **Which grasp is executed.** The pipeline ranks each object's grasps (chapter 5). We take
# the best-ranked *feasible* one, where feasible means: the opening width the rules ask
# for fits the hand (with 5 mm to spare), IK reaches the pre-grasp pose and every
# waypoint of the straight approach, the hand at the grasp pose stays clear of the desk,
# and RRTConnect finds a path. Both rolls of the two-finger hand are tried.

# %% tags=["hide-input"]
from pathlib import Path

import pandas as pd
from IPython.display import display

from repro import network, paper, paths, plots_grasping, prose
from repro.eval.rates import wilson_interval
from repro.data.segments import DataConfig
from repro.sim import experiment as grasp_experiment
from repro.sim import robot
from repro.sim import settings as trial_settings
from repro.sim import trial
from repro.sim.robot import measure_opening
from repro.training import train_or_load

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
net, _, _ = train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                          network.TrainConfig(epochs=epochs))
opening = measure_opening()
print(f"JACO2 two-finger hand, fingers open: {100 * opening:.1f} cm between the finger pads")
prose.glue(opening=f"{100 * opening:.1f} cm", **{f"paper11_{p}": prose.pct(r) for p, r in paper.FIG11_GRASP_SUCCESS.items()})

# %% [markdown]
# ## The hand, and what it can hold
#
# The gap between the open finger pads, measured in simulation, is **{glue:md}`opening`**. The open
# hand is a V: the gap narrows from the fingertips towards the palm, so an object slides
# only as deep into the hand as its width allows (`Jaco2.insertion`), and the grasp is
# always made with the distal half of the fingers.
#
# That settles a question the paper leaves open. Its size range (10 × 5 × 10 to
# 25 × 17 × 31 cm) is mostly wider than 12 cm: every rule grasp of a box closes across
# one of its horizontal edges (10–25 and 10–31 cm), every grasp of a cylinder or a sphere
# across its diameter (10–25 cm). The share of the range the hand can hold at all:

# %%
share = grasp_experiment.share_that_fits()
for prim, v in share.items():
    print(f"{prim:10s} {100 * v:5.1f} % of the paper's size range fits the JACO2 hand")

# %% [markdown]
# With objects from the whole range, almost nine trials in ten would fail before the arm
# moves. The paper's own failure analysis implies its objects fitted the hand (a failure
# it reports is an over-estimated size exceeding the opening), so we draw each object
# from the paper's range and keep the draws whose narrowest rule grasp fits the hand with
# 1 cm to spare (`TrialConfig.graspable_only`). The last section runs the whole range too.
#
# Other choices the paper does not state, ours: objects of 200 g with friction
# coefficient 1.0 (fingers 1.2), placed up to 5 cm from the desk point 50 cm in front of
# the arm, any yaw; cylinders stand or lie with equal probability, as in chapter 1.
#
# **Seeds.** The reported trials use seeds 1000–1029 per primitive
# (`repro.data.seeds.GRASP_TRIALS`). While the simulation was built we looked at seeds 0–29
# only, and chose there: how deep the hand goes (the V insertion above), that ties of the
# minimum-width rule (a sphere) close parallel to the desk, the fingertip coupling
# (tips follow the proximal joints 1:1) and the lift speed (15 cm/s); the sensitivity
# section at the end shows the last two on those development seeds.
#
# ## The set-up (Figure 10) and one trial

# %% tags=["hide-input"]
cfg = trial_settings.TrialConfig(opening=opening)
seed = grasp_experiment.TRIAL_SEED_BASE
first = trial.run_trial(seed, "hexahedron", net, cfg, frames=True)
display(prose.table(grasp_experiment.trial_summary(first.row()).rename_axis(""), name="tab-first-trial", caption=(
    "The first trial of the experiment in words: the object drawn (primitive and true size), the "
    "primitive the method saw, the grasp it executed (the surface approached, the rule that set "
    "the closing direction, the opening needed), how many ranked candidates it went through, "
    "and the outcome.")))

# %% mystnb={"figure": {"caption": "Paper's Figure 10, ours: one grasp trial in pybullet, stage by stage, seen by the scene camera: the object on the desk, the JACO2 hand approaching along the chosen approach direction, closing, lifting and holding. The caption above each frame names the stage.", "name": "fig-10"}, "image": {"alt": "A strip of simulator frames of the JACO2 arm grasping and lifting a box."}}
fig = plots_grasping.trial_frames(first.frames, f"one trial: a hexahedron (seed {seed})")

# %% [markdown]
# ## Figure 11: grasp success per object primitive
#
# The trials run in two worker processes, one per core, each with its own pybullet
# world (`run_experiment(..., workers=...)`). A trial depends on its seed alone, so the
# table is the same with one worker, to the last digit; only the chapter takes half as
# long.

# %% tags=["hide-input"]
trials, frames = grasp_experiment.run_experiment(n_per_primitive, net, cfg)
fig11 = grasp_experiment.fig11_table(trials)
display(prose.table(grasp_experiment.setting_summary(fig11, trials), name="tab-fig11", caption=(
    "Grasp trials per object primitive (the numbers of Figure 11 below). "
    + grasp_experiment.SETTING_COLUMNS)))
fig11.to_csv(out / "fig11.csv", index=False)
trials.to_csv(out / "grasp_trials.csv", index=False)
print(f"{len(trials)} trials, {100 * trials.success.mean():.1f} % lifted overall")

# %% mystnb={"figure": {"caption": "Paper's Figure 11, ours: the share of trials in which the JACO2 lifts and holds the object, per object primitive, our run (red) beside the paper's (grey). Error bars: 95 % Wilson intervals of our rates.", "name": "fig-11"}, "image": {"alt": "Bar chart of grasp success per object primitive, ours beside the paper's."}}
fig = plots_grasping.figure11(fig11)
fig.savefig(out / "fig11.png", dpi=120)

# %% [markdown]
# ## Why trials fail (Figure 12)
#
# Each failed trial is put in the first category that applies: no object found; the
# wrong primitive (the root cause when a misclassified object is then dropped); every
# candidate wider than the opening; no candidate reachable (IK, desk clearance or
# planning); the arm touching the desk during the approach (Figure 12 A/B); no finger
# touching the object after closing; the object slipping out during the lift or hold.

# %% tags=["hide-input"]
failures = grasp_experiment.failure_table(trials)
display(prose.table(failures, name="tab-fig11-failures", caption=(
    "The failed trials of Figure 11 counted by the first thing that went wrong (rows, in the "
    "order a trial meets them) and by object primitive (columns).")))
failures.to_csv(out / "fig11_failures.csv")

# %% mystnb={"figure": {"caption": "One failed trial of Figure 11 for each kind of failure that occurred, a row each (its title: the primitive, the trial's seed, the failure and the grasped surface), stage by stage as in Figure 10. No picture where every trial succeeded.", "name": "fig-11-failures"}, "image": {"alt": "Rows of simulator frames of failed grasp trials."}}
fig = plots_grasping.trial_strips(grasp_experiment.failure_examples(trials, frames))

# %% [markdown]
# **Figure 12: the desk.** The paper's Figure 12 shows two failed grasps (A, B: side
# approaches to a low object, the hand meeting the desk) beside the ideal one (C, from
# above). Our ranking already prefers approaches from above, and the feasibility check
# drops grasps whose hand would touch the desk. Switching that check off executes the
# best-ranked reachable grasp as the paper did; the table shows how often the desk is
# then hit, and the figure below puts the first such trial beside the same trial with the
# check on.

# %% tags=["hide-input"]
no_check = trial_settings.TrialConfig(opening=opening, desk_check=False)
table_nc, trials_nc, frames_nc = grasp_experiment.run_setting("no desk check", n_per_primitive, net, no_check)
display(prose.table(grasp_experiment.setting_summary(table_nc, trials_nc), name="tab-no-desk-check", caption=(
    "The Figure 11 trials again with the desk check off (the same seeds, objects and scans). "
    + grasp_experiment.SETTING_COLUMNS)))

# %% mystnb={"figure": {"caption": "Paper's Figure 12, ours: the first trial without the desk check in which the hand hits the desk on its approach (top row, the paper's A/B), and the same object, pose and scan with the check on (bottom row), where the ranking moves on to a grasp the hand can reach (the paper's ideal C). Stage by stage as in Figure 10; no picture when no trial hit the desk.", "name": "fig-12"}, "image": {"alt": "Two rows of simulator frames: a grasp whose hand hits the desk, and the same object grasped from above."}}
strips = []
for r in trials_nc[trials_nc.failure == "desk collision on approach"].head(1).itertuples():
    again = trial.run_trial(int(r.seed), r.primitive, net, cfg, frames=True)     # the same trial, check on
    checked = again.row()
    strips = [(f"no desk check: {r.primitive} (seed {r.seed}), grasp on its {r.surface}: the arm touches the desk on the approach",
               frames_nc[(r.primitive, r.seed)]),
              (f"desk check on: grasp on its {checked['surface']}: "
               f"{'lifted' if checked['success'] else checked['failure']}",
               again.frames)]
fig = plots_grasping.trial_strips(strips)

# %% [markdown]
# ## Perception against the robot
#
# The same trials with the grasp rules applied to the *true* shape (no scan, no network):
# what is left are the robot's own failures. The difference to Figure 11 is what
# perception costs.

# %% tags=["hide-input"]
gt = trial_settings.TrialConfig(opening=opening, perception="ground_truth")
table_gt, trials_gt, _ = grasp_experiment.run_setting("true shape", n_per_primitive, None, gt)
display(prose.table(grasp_experiment.setting_summary(table_gt, trials_gt), name="tab-true-shape", caption=(
    "The Figure 11 trials again with the true primitive, size and pose in place of the "
    "estimated ones (the grasp rules and the hand unchanged). "
    + grasp_experiment.SETTING_COLUMNS)))

# %% [markdown]
# ## The paper's whole size range
#
# The same trials with objects from the paper's whole range, most of them wider than the
# hand. The pipeline reports such objects as too wide instead of attempting them.

# %% tags=["hide-input"]
full = trial_settings.TrialConfig(opening=opening, graspable_only=False)
table_full, trials_full, frames_full = grasp_experiment.run_setting("whole size range", n_per_primitive, net, full)
display(prose.table(grasp_experiment.setting_summary(table_full, trials_full), name="tab-whole-range", caption=(
    "Trials with objects drawn from the paper's whole size range, including those wider than "
    "the hand opens. " + grasp_experiment.SETTING_COLUMNS)))

# %% mystnb={"figure": {"caption": "An object of the paper's whole size range that the pipeline does not attempt: every grasp candidate of its fitted primitive is wider than the hand opens (title: its fitted extents).", "name": "fig-too-wide"}, "image": {"alt": "Simulator frame of an object too wide for the hand."}}
fig = plots_grasping.trial_strips(grasp_experiment.failure_examples(trials_full, frames_full, ["wider than the opening"]))

# %%
all_trials = pd.concat([trials, trials_nc, trials_gt, trials_full])
never = [f for f in trial_settings.FAILURES if f not in set(all_trials.failure)]
print("failure kinds that did not occur in any run of this chapter:", ", ".join(never) or "none")
settings = pd.concat([fig11.assign(setting="Figure 11 (objects that fit the hand)"), table_nc, table_gt, table_full],
                     ignore_index=True)
settings.to_csv(out / "grasp_settings.csv", index=False)

# %% [markdown]
# ## Sensitivity of the hand settings (development seeds 0–29)
#
# Two settings chosen on the development seeds, each changed alone: the fingertips
# following the proximal joints at half the angle instead of 1:1, and a lift three times
# slower. Both lose grasps: a slower lift holds the object longer in a grip that slowly
# slides (the open V of the fingers also pushes the object out as they close).

# %% tags=["hide-input"]
dev = []
for name, c in (("chosen settings", cfg),
                ("tips at half the proximal angle", trial_settings.TrialConfig(
                    opening=opening, arm=robot.ArmConfig(tip_ratio=0.5))),
                ("lift at 5 cm/s", trial_settings.TrialConfig(opening=opening, lift_speed=0.05))):
    t, _ = grasp_experiment.run_experiment(n_per_primitive, net, c, seed0=0, progress=False)
    dev.append(grasp_experiment.fig11_table(t).assign(setting=name))
dev = pd.concat(dev, ignore_index=True)
display(prose.table(prose.rate_table(dev, index="setting", columns="primitive"), name="tab-hand-settings",
                    caption=("The share of development trials lifted and held, per object primitive "
                             "(95 % Wilson interval in brackets), with the chosen hand settings and "
                             "with each of two settings changed alone.")))


def failures_of(t, kind=None):
    """Failed trials of a run (of one failure kind)."""
    f = t[~t.success.astype(bool)]
    return f if kind is None else f[f.failure == kind]


def listing(t):
    """The failed trials of a run, one phrase each."""
    f = failures_of(t)
    size = lambda e: " × ".join(f"{100 * float(x):.1f}" for x in e.split()) + " cm"  # noqa: E731
    return "; ".join(f"a {r.primitive} of {size(r.extents)} (seed {r.seed}): {r.failure}"
                     for r in f.itertuples()) or "none"


fig11_rates = dict(zip(fig11.primitive, fig11.rate))
cyl_dev = dev[dev.primitive == "cylinder"].set_index("setting").rate
executed = trials.width.dropna()
prose.glue(
    fig11_successes=prose.num(fig11.successes.sum()), fig11_trials=prose.num(fig11.trials.sum()),
    **{f"fig11_{p}": prose.pct(r) for p, r in fig11_rates.items()},
    fig11_failed=listing(trials),
    gt_said=(f"the failures are {listing(trials_gt)}, so failures near the hand's limit are the hand's "
             "more than perception's" if len(failures_of(trials_gt)) else
             "every trial succeeded, so what failed above failed on what perception made of the "
             "object (its fitted size and pose), not on the hand alone"),
    perfect_low=prose.pct(wilson_interval(n_per_primitive, n_per_primitive)[0]),
    n_per_primitive=prose.num(n_per_primitive),
    wrong_primitive=prose.num(len(failures_of(trials, "wrong primitive"))),
    nc_failed=prose.num(len(failures_of(trials_nc))),
    nc_desk=prose.num(len(failures_of(trials_nc, "desk collision on approach"))),
    nc_slip=prose.num(len(failures_of(trials_nc, "slip during the lift"))),
    width_range=f"{100 * executed.min():.1f}–{100 * executed.max():.1f} cm" if len(executed) else "—",
    full_too_wide=prose.pct(len(failures_of(trials_full, "wider than the opening")) / len(trials_full)),
    dev_cost=prose.points(cyl_dev["chosen settings"] - cyl_dev.drop("chosen settings").min()),
    gt_successes=prose.num(trials_gt.success.sum()))

# %% [markdown]
# ## How this compares with the paper
#
# Of the {glue:md}`fig11_trials` trials of Figure 11 (seeds 1000 on,
# {glue:md}`n_per_primitive` per primitive), {glue:md}`fig11_successes` succeeded:
# {glue:md}`fig11_hexahedron` for hexahedra, {glue:md}`fig11_cylinder` for cylinders and
# {glue:md}`fig11_sphere` for spheres, against the paper's
# {glue:md}`paper11_hexahedron`, {glue:md}`paper11_cylinder` and {glue:md}`paper11_sphere`
# (our target was at least 95 / 90 / 90 %: above the paper's, since our perception is
# better on simulated data). The failed trials: {glue:md}`fig11_failed`. With the rules
# applied to the true shapes {glue:md}`gt_said`. With
# {glue:md}`n_per_primitive` trials a primitive the 95 % interval of a perfect score still
# reaches down to {glue:md}`perfect_low`; the other runs of this chapter show where grasps
# are lost. Why we think we are above the paper:
#
# 1. **Perception is better on our data.** Chapter 6 finds nearly every object
#    primitive right on simulated Kinect V2 scenes; here the SR300 sees a single object
#    from under a metre, and the network (trained on Kinect V2 scenes only) carries over.
#    The paper names misapproximation as one cause of its failures; here
#    {glue:md}`wrong_primitive` trials failed by a wrong primitive.
# 2. **Our feasibility check.** The ranked grasps are tried in turn, and a grasp whose
#    hand would touch the desk is skipped — the paper's Figure 12 A/B failure. Without
#    that check ("no desk check" above) {glue:md}`nc_failed` trials fail,
#    {glue:md}`nc_desk` of them by the hand hitting the desk on the approach (frames
#    above) and {glue:md}`nc_slip` by slipping during the lift.
# 3. **The objects are easy to hold.** Exact primitives of 200 g with high friction, all
#    narrower than the hand in their narrowest grasp direction (the executed grasps close
#    on {glue:md}`width_range`), in a rigid-body simulation. The paper does not say how
#    heavy or slippery its objects were; the sensitivity section shows that the hand
#    settings alone can cost {glue:md}`dev_cost` on cylinders (fingertip coupling, a
#    slower lift).
# 4. **Our objects are smaller than the paper's range suggests**: only objects whose
#    narrowest grasp fits the JACO2's opening are drawn. With the whole range,
#    {glue:md}`full_too_wide` of the trials fail before the arm moves, correctly reported
#    as too wide.
#
# The "true shape" run (the rules applied to the exact shapes) lifts
# {glue:md}`gt_successes` objects against the perceived shapes' {glue:md}`fig11_successes`:
# at this level single trials decide, and both are within each other's intervals. We cannot compare with Gazebo's contact model or MoveIt's exact
# settings; the arm follows the planned joint path kinematically (it is collision-free by
# construction) and only the approach, grasp, lift and hold run under physics.
