"""Benchmarks that print their figures (the performance chapter collects them).

Targets are checked here, by measurement, never by timed unit tests. Each benchmark
returns a one-row-per-measure :class:`pandas.DataFrame` with the target beside it.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np
import pandas as pd

from .data.seeds import BENCH_APPROXIMATE, BENCH_SCANS, BENCH_SEGMENTATION


def machine() -> str:
    """A short description of the machine the figures come from."""
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def bench_scans(n: int = 30, n_objects: int = 10, seed0: int = BENCH_SCANS.start, workers: int = 2) -> pd.DataFrame:
    """Scan generation rate for ``n_objects``-object scenes (sampling, exact ray casting, colour, noise).

    First one process, stage by stage; then ``2 n`` further scans made by ``workers``
    worker processes, as :func:`repro.data.scans.load_or_simulate` makes the scans that
    are not in the cache (cache off here): the pool's start, and the scans per second
    after it. Our target: >= 20 scans/s on 2 cores.
    """
    from .data.scans import POOL_FROM, load_or_simulate
    from .scene import SceneConfig, render_scan, sample_scene

    cfg = SceneConfig(n_objects=n_objects)
    times = {"sample": [], "render+truth+noise": [], "total": []}
    for i in range(n):
        rng = np.random.default_rng(seed0 + i)
        t0 = time.perf_counter()
        spec = sample_scene(rng, cfg)
        t1 = time.perf_counter()
        render_scan(spec, cfg, rng)
        t2 = time.perf_counter()
        times["sample"].append(t1 - t0)
        times["render+truth+noise"].append(t2 - t1)
        times["total"].append(t2 - t0)
    rows = [{"benchmark": "scan generation", "measure": f"{k} (ms, median)",
             "value": round(1e3 * float(np.median(v)), 1), "target": ""} for k, v in times.items()]
    rows.append({"benchmark": "scan generation", "measure": "scans per second, one process (mean)",
                 "value": round(n / float(np.sum(times["total"])), 1), "target": ""})
    n_pool = max(2 * n, POOL_FROM)
    seeds = range(seed0 + n, seed0 + n + n_pool)
    t0, done = time.perf_counter(), []
    for _ in load_or_simulate(seeds, cfg, cache=False, progress=False, workers=workers):
        done.append(time.perf_counter() - t0)
    rows.append({"benchmark": "scan generation", "measure": f"{workers} worker processes: start, to the first scan (s)",
                 "value": round(done[0], 2), "target": ""})
    rows.append({"benchmark": "scan generation", "measure": f"{workers} worker processes: scans per second after the start",
                 "value": round((len(done) - 1) / (done[-1] - done[0]), 1), "target": ">= 20"})
    return pd.DataFrame(rows)


def bench_segmentation(n: int = 30, seed0: int = BENCH_SEGMENTATION.start) -> pd.DataFrame:
    """Whole segmentation (plane, normals, objects, step 1, step 2) of 512x424 frames with 10 objects.

    Our target: <= 100 ms median on 2 cores. The numba
    compilation (cached on disk after the first run) is excluded by a warm-up call.
    """
    import warnings

    from .scene import SceneConfig, simulate
    from .segmentation import SegmentationConfig, segment

    scans = [simulate(seed0 + i, SceneConfig()) for i in range(n)]
    times, stages, convex = [], {}, []
    cfg = SegmentationConfig(object_split="convexity+stacks")   # the command line's default
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        segment(scans[0])
        segment(scans[0], cfg)
        for s in scans:
            t = time.perf_counter()
            segment(s, timings=stages)
            times.append(time.perf_counter() - t)
            t = time.perf_counter()
            segment(s, cfg)
            convex.append(time.perf_counter() - t)
    per_stage = [{"benchmark": "segmentation", "measure": f"{k} (ms, mean)", "value": round(1e3 * v / n, 1),
                  "target": ""} for k, v in stages.items()]
    return pd.DataFrame(per_stage + [
        {"benchmark": "segmentation", "measure": "per frame (ms, median)", "value": round(1e3 * float(np.median(times)), 1),
         "target": "<= 100"},
        {"benchmark": "segmentation", "measure": "per frame (ms, 90th percentile)",
         "value": round(1e3 * float(np.percentile(times, 90)), 1), "target": ""},
        {"benchmark": "segmentation", "measure": "per frame, our convexity split (ms, median)",
         "value": round(1e3 * float(np.median(convex)), 1), "target": "<= 100"},
    ])


def bench_network(n_infer: int = 1024, n_train: int = 256, seed: int = 0) -> pd.DataFrame:
    """Network throughput on random occupancy grids: training samples/s and inference segments/s.

    Our targets: inference >= 500 segments/s; the full
    training profile within 10 minutes (chapter 3 prints its own training time).
    """
    import torch

    from . import network

    torch.set_num_threads(2)
    rng = np.random.default_rng(seed)
    grids = (rng.random((n_infer, 30, 30, 30)) < 0.05).astype(np.uint8)
    net = network.ShapeNets3D()
    rows = []
    for mode in ("off", "auto"):
        if mode == "auto" and not network.use_bf16("auto"):
            continue
        label = "bfloat16" if mode == "auto" else "float32"
        network.predict_proba(net, grids[:64], bf16=mode)
        t = time.perf_counter()
        network.predict_proba(net, grids, bf16=mode)
        rows.append({"benchmark": "network", "measure": f"inference, {label} (segments/s)",
                     "value": round(n_infer / (time.perf_counter() - t)), "target": ">= 500"})
        labels = rng.integers(0, 4, n_train)
        # one small warm-up run first: the first training call of a process pays for
        # allocations and thread start-up, and timed alone it looked half as fast
        network.train(grids[:64], labels[:64], network.TrainConfig(epochs=1, bf16=mode), progress=False)
        for gemm in ((True, False) if mode == "off" else (False,)):
            cfg = network.TrainConfig(epochs=1, bf16=mode, gemm_weight_grad=gemm)
            t = time.perf_counter()
            network.train(grids[:n_train], labels, cfg, progress=False)
            what = label if gemm or mode != "off" else f"{label}, PyTorch's weight gradients"
            rows.append({"benchmark": "network", "measure": f"training, {what} (samples/s)",
                         "value": round(n_train / (time.perf_counter() - t)), "target": ""})
    return pd.DataFrame(rows)


FRAME_BUDGET_MS = 50
"""Our target for one frame of ``approximate`` on 2 cores, either frame kind (a Kinect V2
delivers a frame every 33 ms; 50 ms keeps a grasping loop at 20 frames a second)."""

STAGE_BUDGETS_MS = {
    "simulated": {"segmentation": 20, "network": 20, "fitting": 7, "grasps": 3},
    "real": {"segmentation": 30, "network": 12, "fitting": 5, "grasps": 3},
}
"""How each frame kind's :data:`FRAME_BUDGET_MS` is shared among the stages (our split, in
mean milliseconds). A 512 x 424 Kinect V2 frame of 10 objects holds some 20 segments for
the network; a real 640 x 480 frame has more points to segment (30 ms, the segmentation
target we set for recordings) and so leaves the network, fitting and grasps less."""


def bench_approximate(n: int = 30, seed0: int = BENCH_APPROXIMATE.start, net=None) -> pd.DataFrame:
    """The warm ``repro.pipeline.Pipeline`` on 512x424 frames with 10 objects, per stage.

    Our target: :data:`FRAME_BUDGET_MS` median on 2 cores, each stage within its share
    (:data:`STAGE_BUDGETS_MS`, ``"simulated"``).
    Uses the cached default network of chapter 3 unless ``net`` is given.
    """
    from .pipeline import Pipeline
    from .scene import SceneConfig, simulate

    pipe = Pipeline(net)                           # model loaded, numba and torch warmed up
    scans = [simulate(seed0 + i, SceneConfig()) for i in range(n)]
    totals, stages = _timed_runs(pipe, scans)
    rows = _stage_rows("approximate", stages, n, STAGE_BUDGETS_MS["simulated"])
    rows.append({"benchmark": "approximate", "measure": "per frame (ms, median)",
                 "value": round(1e3 * float(np.median(totals)), 1), "target": f"<= {FRAME_BUDGET_MS}"})
    return pd.DataFrame(rows)


_STAGES = ("segmentation", "network", "fitting", "grasps")


def _timed_runs(pipe, scans, stages: dict | None = None) -> tuple[list, dict]:
    """Run the warm ``pipe`` on each scan: the total seconds of each run, and each stage's
    seconds summed into ``stages`` (a new dict unless given)."""
    stages = {} if stages is None else stages
    totals = []
    for scan in scans:
        t = pipe(scan).timings
        totals.append(t["total"])
        for k in _STAGES:
            stages[k] = stages.get(k, 0.0) + t[k]
    return totals, stages


def _stage_measure(stage: str) -> str:
    """The ``measure`` of a stage's row (:func:`_stage_rows`), which :func:`stage_times` reads back."""
    return f"{stage} (ms, mean)"


def _stage_rows(benchmark: str, stages: dict, runs: int, budgets: dict | None = None) -> list[dict]:
    """One row per stage: its mean milliseconds over ``runs`` runs, its budget (``budgets``) as the target."""
    budgets = budgets or {}
    return [{"benchmark": benchmark, "measure": _stage_measure(k), "value": round(1e3 * v / max(runs, 1), 1),
             "target": f"<= {budgets[k]}" if k in budgets else ""} for k, v in stages.items()]


def stage_times(table: pd.DataFrame) -> pd.DataFrame:
    """The stage means of :func:`bench_approximate` and :func:`bench_approximate_real` rows of ``table``
    beside their budgets: one row per frame kind and stage (``frames, stage, ms, budget_ms``)."""
    rows = []
    for bench, kind in (("approximate", "simulated"), ("approximate, real frames", "real")):
        t = table[table.benchmark == bench]
        for stage, budget in STAGE_BUDGETS_MS[kind].items():
            hit = t[t.measure == _stage_measure(stage)]
            if len(hit):
                rows.append({"frames": kind, "stage": stage, "ms": float(hit.value.iloc[0]), "budget_ms": budget})
    return pd.DataFrame(rows, columns=["frames", "stage", "ms", "budget_ms"])


def bench_grasping(n_per_primitive: int = 30, net=None, trials=None) -> pd.DataFrame:
    """The grasping experiment of chapter 7: ``3 n_per_primitive`` seeded trials, wall time.

    Our target: 90 trials within 10 minutes on 2 cores.
    Each trial: SR300 scan, the whole pipeline, IK, RRTConnect, physics of approach, grasp,
    lift and hold.

    The time reported is the sum of the trials' own wall times (what one process needs;
    the world is set up once). ``trials``: a trial table that already holds these trials
    with their measured ``wall_time`` (chapter 7's ``grasp_trials.csv`` of the same run),
    read instead of running the trials a second time. Without it (or when it holds
    another number of trials) the trials are run here, and the elapsed time with
    :func:`~repro.sim.experiment.default_workers` processes is reported as well.
    """
    from .sim.experiment import default_workers, run_experiment

    n_expected = 3 * n_per_primitive
    extra = []
    if trials is not None and len(trials) == n_expected and "wall_time" in trials:
        source = "chapter 7's trials"
    else:
        t0 = time.perf_counter()
        trials, _ = run_experiment(n_per_primitive, net, progress=False, cache=False)   # timed: never cached
        source = "run here"
        extra = [{"benchmark": "grasping", "measure": f"elapsed with {default_workers()} worker(s) (s)",
                  "value": round(time.perf_counter() - t0, 1), "target": ""}]
    total = float(trials.wall_time.sum())
    n = len(trials)
    return pd.DataFrame(extra + [
        {"benchmark": "grasping", "measure": f"{n} trials (s)", "value": round(total, 1),
         "target": "<= 600" if n == 90 else ""},
        {"benchmark": "grasping", "measure": "per trial (s, mean)", "value": round(total / max(n, 1), 2), "target": ""},
        {"benchmark": "grasping", "measure": "simulated per trial (s, mean)",
         "value": round(float(trials.sim_time.mean()), 2), "target": ""},
        {"benchmark": "grasping", "measure": f"timed from: {source}", "value": float("nan"), "target": ""},
    ])


BENCHMARKS = {"scans": bench_scans, "segmentation": bench_segmentation, "network": bench_network,
              "approximate": bench_approximate, "grasping": bench_grasping}
"""Name -> benchmark function (``repro bench NAME``)."""


def real_frames() -> dict:
    """The real 640 x 480 frames the segmentation is timed on beside Open3D's path: the first
    mOSD test scenes of its "boxes" and "complex" groups and the two PCL scans of chapter 4
    (timed only; nothing is tuned on them)."""
    from . import io, paths
    from .data import mosd

    frames = {}
    test = mosd.scenes("test")
    for g in ("boxes", "complex"):
        name = next((n for n in test if mosd.group(n) == g), None)
        if name is not None:
            frames[f"mOSD {name} ({g})"] = mosd.load(name)
    for f, label in (("milk_cartoon_all_small_clorox.pcd", "PCL floor scan"),
                     ("table_scene_mug_stereo_textured.pcd", "PCL mug (stereo)")):
        frames[label] = io.load_scan(paths.data_dir() / "real" / f)
    return frames


def bench_approximate_real(frames: dict | None = None, repeats: int = 3, net=None) -> pd.DataFrame:
    """The warm ``repro.pipeline.Pipeline`` on real 640 x 480 recordings (:func:`real_frames`), with
    what ``repro approximate`` runs on them: our convexity split with stack cuts and step 2 at
    :data:`repro.real_training.REAL_SCAN_ANGLE`. Per frame the median milliseconds over
    ``repeats`` runs; per stage the mean over every run.

    The network's weights do not change its time, so ``net`` defaults to chapter 3's cached
    network (the one for recordings has the same layers) and the benchmark needs nothing
    chapter 9 trains.
    """
    from .pipeline import Pipeline, PipelineConfig
    from .real_training import real_scan_segmentation
    from .segmentation import SegmentationConfig

    frames = frames if frames is not None else real_frames()
    cfg = PipelineConfig(segmentation=real_scan_segmentation(SegmentationConfig(object_split="convexity+stacks")))
    pipe = Pipeline(net, cfg)
    stages, rows = {}, []
    for name, scan in frames.items():
        pipe(scan)                                          # the frame's first call, not timed
        totals, _ = _timed_runs(pipe, [scan] * repeats, stages)
        rows.append({"benchmark": "approximate, real frames", "measure": f"{name}: per frame (ms, median)",
                     "value": round(1e3 * float(np.median(totals)), 1), "target": f"<= {FRAME_BUDGET_MS}"})
    return pd.DataFrame(_stage_rows("approximate, real frames", stages, repeats * len(frames),
                                    STAGE_BUDGETS_MS["real"]) + rows)


def open3d_path(points: np.ndarray, radius: float = 0.02, plane_distance: float = 0.008,
                cluster_eps: float = 0.02, min_points: int = 10) -> np.ndarray:
    """What a user would run instead of our segmentation, with Open3D's standard calls at our
    scales: k-d-tree normals (``estimate_normals``, 2 cm, 30 neighbours), the support plane
    by RANSAC (``segment_plane``, 8 mm, 200 hypotheses) and DBSCAN on the rest
    (``cluster_dbscan``, 2 cm). Returns the DBSCAN label of every point off the plane."""
    from .io import open3d

    o3d = open3d()
    pts = points.reshape(-1, 3)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[np.isfinite(pts).all(1)].astype(np.float64)))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=30))
    _, inliers = pcd.segment_plane(distance_threshold=plane_distance, ransac_n=3, num_iterations=200)
    rest = pcd.select_by_index(inliers, invert=True)
    return np.asarray(rest.cluster_dbscan(eps=cluster_eps, min_points=min_points))


def bench_against_open3d(frames: dict | None = None, repeats: int = 3) -> pd.DataFrame:
    """Our segmentation (support plane, objects, both steps) against :func:`open3d_path` on
    the same real frames (:func:`real_frames`): median milliseconds of each over ``repeats``
    runs (ours after a warm-up call), and how many times longer Open3D's path takes.

    The two do not do the same work: ours also splits every object into surfaces (the
    paper's two steps), which Open3D has no call for; Open3D's DBSCAN is its object split.
    """
    import warnings

    from .io import open3d
    from .segmentation import SegmentationConfig, segment

    convexity = SegmentationConfig(object_split="convexity+stacks")   # the command line's default
    o3d = open3d()
    o3d.utility.random.seed(0)
    frames = real_frames() if frames is None else frames
    rows, ratios = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, scan in frames.items():
            segment(scan)                    # warm-up: numba's compiled stages load from its cache
            segment(scan, convexity)         # (the convexity split's own compiled stage too)
            ours, theirs, split = [], [], []
            for _ in range(repeats):
                t = time.perf_counter()
                segment(scan)
                ours.append(time.perf_counter() - t)
                t = time.perf_counter()
                segment(scan, convexity)
                split.append(time.perf_counter() - t)
                t = time.perf_counter()
                open3d_path(scan.points)
                theirs.append(time.perf_counter() - t)
            a, b = float(np.median(ours)), float(np.median(theirs))
            ratios.append(b / a)
            rows += [{"benchmark": "vs Open3D", "measure": f"{name}: ours (ms, median)", "value": round(1e3 * a, 1),
                      "target": ""},
                     {"benchmark": "vs Open3D", "measure": f"{name}: ours, convexity split (ms, median)",
                      "value": round(1e3 * float(np.median(split)), 1), "target": "<= 100"},
                     {"benchmark": "vs Open3D", "measure": f"{name}: Open3D's path (ms, median)",
                      "value": round(1e3 * b, 1), "target": ""}]
    rows.append({"benchmark": "vs Open3D", "measure": "Open3D's path ÷ ours (median over the frames)",
                 "value": round(float(np.median(ratios)), 1), "target": ""})
    return pd.DataFrame(rows)


COLUMNS = "*value*: what this machine measured; *our target*: the figure we aim for, where we set one."
"""What the columns of :func:`shown` mean, for the caption of its table."""


def shown(table):
    """A benchmark table (one benchmark) as the book shows it: indexed by measure, empty
    cells blank (not NaN), the ``target`` column named ``our target``."""
    return table.rename(columns={"target": "our target"}).drop(columns="benchmark").set_index("measure").fillna("")
