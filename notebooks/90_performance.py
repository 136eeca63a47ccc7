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
# # Performance

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""   # where CSV results go; empty means build/results
n_bench = 30      # repetitions per benchmark
n_grasp_trials = 30      # grasp trials per object primitive (chapter 7)
n_open3d = 3             # timed runs per real frame, ours and Open3D's path
n_train_scenes = 150     # the network of chapter 3 (loaded from the cache)
n_val_scenes = 60
epochs = 5
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_bench": 3,
        "n_grasp_trials": 1,
        "n_open3d": 1,
        "n_train_scenes": 4,
        "n_val_scenes": 2,
        "epochs": 1,
    },
}

# %% [markdown]
# Every speed target we set ourselves is checked here, by measurement on the machine that
# builds the book (never by a timed unit test): a reader who reruns the book on a laptop
# should wait minutes, not hours, and a robot in a grasping loop should not wait on the
# perception. Each row gives the figure measured and, where we set one, our target.

# %%
from pathlib import Path

import pandas as pd
from IPython.display import display

from repro import benchmarks, network, paths, plots, prose
from repro.data.segments import DataConfig
from repro.training import train_or_load

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
print("machine:", benchmarks.machine())

net, _, _ = train_or_load(DataConfig(n_train_scenes=n_train_scenes, n_val_scenes=n_val_scenes),
                          network.TrainConfig(epochs=epochs))

# %% [markdown]
# ## Scan generation (chapter 1)
#
# Sampling a 10-object scene, ray casting it exactly (depth, ground truth and colour)
# and adding noise: first in one process, stage by stage, then as the book makes the
# scans that are not in its cache, in one worker process per core. Target: at least 20
# scans per second on 2 cores.

# %% tags=["hide-input"]
scans = benchmarks.bench_scans(n=n_bench)
display(prose.table(benchmarks.shown(scans), name="tab-bench-scans", caption=(
    "Generating 10-object scans: the median milliseconds to sample a scene, to ray cast it with its ground truth, colour and noise, and in all, and the scans per second of one process; "
    "then two worker processes: the seconds until their first scan (starting Python and importing the simulator) and the scans per second after that. "
    + benchmarks.COLUMNS)))

# %% [markdown]
# A profile of the renderer showed little of its time in the ray casting itself: most of
# it went to numpy passes over arrays whose rows hold two or three numbers (the desk's x
# and y, a box's three slabs), where numpy runs a slow inner loop of that length, and to
# the noise model's dozen passes and scatters over every pixel. The renderer now works
# one column at a time, and the Kinect V2 noise runs as one compiled (numba) pass that
# keeps numpy's float32 or float64 at every step, so each scan is bit for bit the scan it
# was before and no cached data set had to be made again (a test holds the compiled pass
# to the array form, to the bit). The same short loops, and a copy of the whole cloud, came
# out of the segmentation's first steps and the voxelization.

# %% [markdown]
# ## Segmentation (chapter 2)
#
# Support plane, normals, objects, step 1 and step 2 of one 512 × 424 frame with 10
# objects, per stage and in total. Target: at least as fast as 100 ms median on 2 cores.
# For scale, PCL 1.13's own path (plane RANSAC, k-NN normals, RegionGrowing on the object
# points) takes 340–550 ms on the 640 × 480 real scans of chapter 2.

# %% tags=["hide-input"]
segmentation = benchmarks.bench_segmentation(n=n_bench)
display(prose.table(benchmarks.shown(segmentation), name="tab-bench-segmentation", caption=(
    "Segmenting one 512 × 424 frame, stage by stage (mean milliseconds) and per frame (median and 90th percentile), "
    "with the paper's object split; the last row with our convexity split (chapter 2, the command line's default). "
    + benchmarks.COLUMNS)))
seg_ms = segmentation.set_index("measure").value
prose.glue(seg_paper_ms=prose.num(seg_ms["per frame (ms, median)"]),
           seg_convex_ms=prose.num(seg_ms["per frame, our convexity split (ms, median)"]))

# %% [markdown]
# The convexity split, which separates objects that touch, makes a frame take
# {glue:md}`seg_convex_ms` ms instead of {glue:md}`seg_paper_ms` ms (median): it measures
# every connection between two step-1 segments where they meet, in one compiled pass.
#
# The largest single cost of a frame used to be one k-d tree. Pixels that the image grid
# leaves without a neighbour on a row or a column (faces seen nearly edge-on) take their
# normals from their nearest points in 3-D, and scipy's `cKDTree` was built, every frame,
# over all object candidates (tens of thousands) for a few hundred such pixels, and on
# real frames a few dozen. A search in growing shells of a cell grid now finds the same
# neighbours without building a tree (the stage "normals and neighbours" above). The
# answers stay the tree's to the last bit: with no two neighbours equally far their
# order is fixed, and where the quantized depth of a real sensor makes two equally far,
# every order of them is tried and the grid's answer is kept only when all give the same
# normal; otherwise the tree is built as before. Step 1's seed order (a radix sort in
# place of numpy's merge sort), the fragment absorption and
# the RANSAC inlier count were compiled or reshaped the same way, with the same answers.

# %% [markdown]
# ## Network (chapter 3)
#
# Inference and training throughput of the 3D ShapeNets-style network on 30³ grids, in
# float32 and (where the CPU supports it natively) bfloat16. Target: at least 500
# segments per second for inference; training of the full profile within 10 minutes
# (chapter 3 reports the seconds per epoch of the real run).

# %% tags=["hide-input"]
net_bench = benchmarks.bench_network()
display(prose.table(benchmarks.shown(net_bench), name="tab-bench-network", caption=(
    "The network: segments per second at inference, training samples per second. "
    + benchmarks.COLUMNS)))

# %% [markdown]
# ## The whole method on one frame (chapters 4 and 5)
#
# The warm `repro.pipeline.Pipeline` (network loaded and compiled stages warmed up once, as
# for a live sensor; its results are `repro.pipeline.approximate`'s) on a 512 × 424 frame
# with 10 objects: segmentation, voxelization and network, fitting, grasps. Target: at
# most 50 ms median on 2 cores, the budget shared among the stages as the table's target
# column gives (an earlier target of ours was 150 ms; a grasping loop at the sensor's
# pace needs the lower one).
#
# Two earlier changes did much of the work so far. The graph steps of the segmentation
# (pixel-neighbour edges, Euclidean clusters, the adjacency of step 1) are compiled with numba rather than
# assembled from numpy sorts and scatters, and `approximate` runs numpy's BLAS on one
# thread: OpenBLAS's worker threads keep spinning for a while after each matrix product,
# and on two cores they took the CPU from torch's threads in the network stage that
# follows the segmentation (the forward pass of a frame's segments took nearly twice as
# long when we profiled it).

# %% tags=["hide-input"]
approx = benchmarks.bench_approximate(n=n_bench, net=net)
display(prose.table(benchmarks.shown(approx), name="tab-bench-approximate", caption=(
    "The whole approximation of one frame, stage by stage (mean milliseconds), and per frame (median). "
    + benchmarks.COLUMNS)))

# %% [markdown]
# ## The grasping experiment (chapter 7)
#
# 30 trials per object primitive, each an SR300 scan, the whole method, inverse
# kinematics, an RRTConnect plan and the physics of approach, grasp, lift and 2 s hold.
# Target: the 90 trials within 10 minutes on 2 cores. The figure is the sum of the
# trials' own wall times (the physics world is set up once for all of them); chapter 7
# runs the trials two at a time, one per core, so each takes a little longer than alone
# and the chapter about half of that sum.

# %% tags=["hide-input"]
# Chapter 7 has just run and timed these very trials (seeds 1000-1029 per primitive) when
# this notebook runs after it in one reproduction: their measured times are summed rather
# than the 90 trials run a second time. Run alone, the notebook times them itself.
previous = out / "grasp_trials.csv"
grasp_bench = benchmarks.bench_grasping(n_per_primitive=n_grasp_trials, net=net,
                                        trials=pd.read_csv(previous) if previous.is_file() else None)
display(prose.table(benchmarks.shown(grasp_bench), name="tab-bench-grasping", caption=(
    "The grasp trials: wall-clock seconds in all and per trial, the simulated seconds per trial, and where the times come from. "
    + benchmarks.COLUMNS)))

# %% [markdown]
# ## Beside Open3D's standard path (real frames)
#
# What a user would reach for instead of chapter 2's segmentation: Open3D's k-d-tree
# normals (`estimate_normals`), its RANSAC plane (`segment_plane`) and DBSCAN on the
# rest (`cluster_dbscan`), at our scales (2 cm neighbourhoods, an 8 mm plane band),
# timed on the same real 640 × 480 frames as our `segment()`: two mOSD test scenes of
# chapter 2 and the two PCL scans of chapter 4. Ours does more (it also cuts every object
# into surfaces, the paper's two steps); Open3D's DBSCAN is only the object split.

# %% tags=["hide-input"]
vs_open3d = benchmarks.bench_against_open3d(repeats=n_open3d)
display(prose.table(benchmarks.shown(vs_open3d), name="tab-bench-open3d", caption=(
    "Our segmentation (with the paper's object split, then with our convexity split) and Open3D's "
    "standard path on the same real frames: the median milliseconds of each per frame, and how many "
    "times longer Open3D's path takes than ours with the paper's split (the median of the frames' ratios).")))
ratio = vs_open3d.value.iloc[-1]
prose.glue(open3d_ratio=f"{ratio:.0f} times" if ratio >= 2 else f"{ratio:.1f} times")

# %% [markdown]
# Open3D's path takes {glue:md}`open3d_ratio` as long as ours on these frames, most of
# it in DBSCAN on the points off the plane and in the k-d-tree search behind every
# point's normal; ours works on the image grid, where a point's neighbours are known
# without a search.

# %% [markdown]
# ## The whole method on real frames
#
# The same real frames through the warm `Pipeline` with what `repro approximate` runs on
# recordings (our convexity split with stack cuts, step 2's angle chosen on the mOSD
# learn split; chapter 9), timed per stage as above. The network's weights do not change
# its time, so chapter 3's stands in for the one trained on real segments. Our target
# for a live grasping loop is at most 50 ms a frame (a Kinect delivers one every 33 ms).

# %% tags=["hide-input"]
approx_real = benchmarks.bench_approximate_real(repeats=n_open3d, net=net)
display(prose.table(benchmarks.shown(approx_real), name="tab-bench-approximate-real", caption=(
    "The whole approximation of real 640 × 480 frames with the setting for recordings: stage by stage "
    "(mean milliseconds over every run) and per frame (median). " + benchmarks.COLUMNS)))

# %% [markdown]
# ## Where a frame's time goes
#
# The stage means of both kinds of frame beside the budgets that would make a frame take
# 50 ms. Over their budget on this machine: {glue:md}`stages_over`. Furthest over it:
# {glue:md}`stages_furthest`.

# %% tags=["hide-input"] mystnb={"figure": {"caption": "Where the time of one frame of the whole method goes: per frame kind, the mean milliseconds of each stage on this machine (stacked), and below them the budgets that add up to the 50 ms target (dashed line).", "name": "fig-bench-stages"}, "image": {"alt": "Stacked horizontal bars of stage times per frame kind, measured against budget."}}
stages = benchmarks.stage_times(pd.concat([approx, approx_real], ignore_index=True))
over = {k: ", ".join(g.stage[g.ms > g.budget_ms]) or "none" for k, g in stages.groupby("frames", sort=False)}
furthest = {k: g.loc[(g.ms - g.budget_ms).idxmax()] for k, g in stages.groupby("frames", sort=False)}
prose.glue(stages_over="; ".join(f"on {k} frames {v}" for k, v in over.items()),
           stages_furthest="; ".join(f"on {k} frames {r.stage}, {prose.num(r.ms)} ms against {r.budget_ms}"
                                     for k, r in furthest.items()))
fig = plots.stage_budgets(stages, benchmarks.FRAME_BUDGET_MS)
fig.savefig(out / "approximate_stages.png", dpi=110)

# %%
table = pd.concat([scans, segmentation, net_bench, approx, grasp_bench, vs_open3d, approx_real], ignore_index=True)
table.to_csv(out / "benchmarks.csv", index=False)
