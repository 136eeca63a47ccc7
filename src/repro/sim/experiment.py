"""The grasping experiment (chapters 7 and 8): many seeded trials on a worker pool, and their tables.

The reported trials of primitives use :data:`repro.data.seeds.GRASP_TRIALS` (1000, 1001,
...; seeds below 1000 were used while the simulation and its settings were developed,
chapter 7 says which), those of the YCB meshes :data:`repro.data.seeds.MESH_TRIALS`.
"""

from __future__ import annotations

import numpy as np

from .. import paper
from ..data.seeds import GRASP_TRIALS, MESH_TRIALS
from ..eval.rates import rate_row, rate_text
from ..primitives import ObjectPrimitive
from ..scene import sample_shape
from ..workers import cluster_address, default_workers, imap
from .settings import FAILURES, PRIMITIVES, TrialConfig
from .trial import TrialResult, narrowest_width, run_mesh_trial, run_trial
from .world import World

TRIAL_SEED_BASE = GRASP_TRIALS.start
"""First seed of the reported trials of chapter 7 (1000)."""

MESH_TRIAL_SEED_BASE = MESH_TRIALS.start
"""First seed of chapter 8's grasp trials of the YCB meshes (2000)."""


_WORKER: dict = {}
"""State of a trial worker process: the network, and its own pybullet world for the settings last used."""


def _start_worker(net) -> None:
    _WORKER["net"] = net                   # torch is single-threaded here (repro.workers)


def _worker_world(cfg: TrialConfig) -> World:
    """The worker's world for trials of ``cfg``: kept while the settings stay (a worker
    lives on across experiments, repro.workers), made anew when they change."""
    if _WORKER.get("cfg") != cfg:
        if "world" in _WORKER:
            _WORKER["world"].close()
        _WORKER.update(world=World(cfg), cfg=cfg)
    return _WORKER["world"]


def _trial_keeping_frames(job, net, cfg: TrialConfig, world: World) -> TrialResult:
    """One job ``(primitive or mesh name, seed, keep)`` of :func:`run_experiment`, with
    snapshots only when ``keep`` (rendering them is a quarter of a trial's time)."""
    what, seed, keep = job
    trial = run_trial if what in PRIMITIVES else run_mesh_trial
    return trial(seed, what, net, cfg, world, frames=bool(keep))


def _worker_trial(job_and_settings):
    job, cfg = job_and_settings
    return _trial_keeping_frames(job, _WORKER["net"], cfg, _worker_world(cfg))


def trials_key(n_per_primitive: int, net, cfg: TrialConfig, seed0: int, keep_frames, objects):
    """Cache key of a set of trials (stage ``"grasp-trials"``), or None when ``net`` has no key of its own.

    The parent is the network (its ``meta["cache_key"]``, set by
    :func:`repro.training.train_or_load`); trials on the true shapes have no parent.
    """
    import dataclasses

    from .. import cache

    parents = []
    if cfg.perception == "network":
        key = getattr(net, "meta", {}).get("cache_key")
        if not key:
            return None
        parents = [cache.Key(key[0], key[1], {})]
    config = {"trial": dataclasses.asdict(cfg), "n_per_primitive": int(n_per_primitive), "seed0": int(seed0),
              "objects": list(objects), "keep_frames": sorted([str(a), int(b)] for a, b in keep_frames)}
    return cache.key("grasp-trials", config, parents)


def run_experiment(n_per_primitive: int = 30, net=None, cfg: TrialConfig = TrialConfig(), seed0: int = GRASP_TRIALS.start,
                   progress: bool = True, keep_frames=(), workers: int | None = None, objects=PRIMITIVES,
                   cache: bool = True) -> tuple:
    """``n_per_primitive`` seeded trials of each primitive; returns ``(trials DataFrame, frames)``.

    ``objects`` names what is grasped: primitives (:func:`run_trial`, default: all three)
    or YCB mesh names (:func:`run_mesh_trial`, chapter 8), ``n_per_primitive`` trials each.
    ``frames`` maps ``(primitive or mesh, seed)`` to the snapshots of the trials named in
    ``keep_frames`` and of the first trial of every failure category.

    ``workers`` (default :func:`default_workers`) processes run the trials side by side,
    each with its own pybullet world. A trial's outcome depends on its seed alone (the
    world is reset for every trial), so the table is the same for any number of workers
    (a test checks it; on the 90 trials of Figure 11 two workers gave the one-worker
    table to the last digit), apart from the measured ``wall_time``.

    With ``cache`` the trials are kept under ``build/trials`` (stage ``"grasp-trials"``
    of :mod:`repro.cache`, keyed by the settings, the seeds and the network's key) and
    read back by a later run; ``wall_time`` is then what the trials took when they ran.
    """
    from .. import cache as artifacts
    from ..pipeline import default_model

    if cfg.perception == "network" and net is None:
        net = default_model()
    k = trials_key(n_per_primitive, net, cfg, seed0, keep_frames, objects) if cache else None
    if k is None:
        return _run_trials(n_per_primitive, net, cfg, seed0, progress, keep_frames, workers, objects)
    return artifacts.load_or_make(
        k, lambda: _run_trials(n_per_primitive, net, cfg, seed0, progress, keep_frames, workers, objects),
        lambda value, tmp: artifacts.save_arrays(_trials_arrays(*value), tmp),
        lambda f: _arrays_trials(artifacts.load_arrays(f)))


def _trials_arrays(trials, frames) -> dict:
    """Trial table and snapshots as plain arrays (for the cache)."""
    import json

    from ..cache import table_arrays

    index, arrays = [], {}
    for (what, seed), shots in frames.items():
        for i, (title, image) in enumerate(shots):
            arrays[f"frame/{len(index)}"] = image
            index.append([what, int(seed), i, title])
    return {**table_arrays(trials), **arrays, "frame/index": np.array(json.dumps(index))}


def _arrays_trials(arrays: dict) -> tuple:
    """The ``(trials, frames)`` of :func:`_trials_arrays`."""
    import json

    from ..cache import arrays_table

    frames: dict = {}
    for n, (what, seed, _, title) in enumerate(json.loads(str(arrays["frame/index"]))):
        frames.setdefault((what, seed), []).append((title, arrays[f"frame/{n}"]))
    return arrays_table(arrays), frames


def _run_trials(n_per_primitive, net, cfg, seed0, progress, keep_frames, workers, objects) -> tuple:
    """:func:`run_experiment` without the cache."""
    import pandas as pd

    from ..progress import bar

    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = [(p, seed0 + i, (p, seed0 + i) in keep_frames) for p in objects for i in range(n_per_primitive)]
    shown = dict(total=len(jobs), desc="grasp trials", enabled=progress, mininterval=5)
    if (workers == 1 or len(jobs) < 2) and not cluster_address():
        with World(cfg) as world:
            results = [_trial_keeping_frames(job, net, cfg, world) for job in bar(jobs, **shown)]
    else:       # a local pool, or a Dask cluster where REPRO_CLUSTER says so (repro.workers)
        results = list(bar(imap(_worker_trial, [(j, cfg) for j in jobs], workers, _start_worker, (net,)), **shown))
    rows, frames, seen_failures, again = [], {}, set(), []
    for (prim, seed, keep), r in zip(jobs, results):
        if keep:
            frames[(prim, seed)] = r.frames
            seen_failures.add(r.failure)
        elif r.failure and r.failure not in seen_failures:    # the first failure of its kind is shown
            frames[(prim, seed)] = None                       # its place in the jobs' order, filled below
            again.append((prim, seed, r))
            seen_failures.add(r.failure)
        rows.append(r.row())
    if again:       # run once more with snapshots: a trial is a function of its seed and settings
        with World(cfg) as world:
            for prim, seed, first in again:
                r = _trial_keeping_frames((prim, seed, True), net, cfg, world)
                if _outcome(r) != _outcome(first):
                    raise RuntimeError(f"trial {prim} seed {seed} gave another outcome when run again for its "
                                       f"snapshots: {_outcome(first)} then {_outcome(r)}")
                frames[(prim, seed)] = r.frames
    return pd.DataFrame(rows), frames


def _outcome(r: TrialResult) -> dict:
    """A trial's row without its wall-clock time: what must repeat when the trial is run again."""
    row = r.row()
    row.pop("wall_time")
    return row


def fig11_table(trials, reference: dict = paper.FIG11_GRASP_SUCCESS):
    """``primitive, trials, successes, rate, ci_low, ci_high, paper_rate`` per primitive (Figure 11)."""
    import pandas as pd

    rows = []
    for prim in PRIMITIVES:
        t = trials[trials.primitive == prim]
        k, n = int(t.success.sum()), len(t)
        rows.append({"primitive": prim, "trials": n, **rate_row(k, n), "paper_rate": reference.get(prim, np.nan)})
    return pd.DataFrame(rows)


def mesh_grasp_table(trials, reference=None):
    """Per YCB mesh (chapter 8): ``mesh, primitive, trials, successes, rate, ci_low,
    ci_high``, how often each object primitive was predicted (``predicted_<name>``, and
    ``predicted_nothing`` when no object was found) and, given ``reference`` (a
    :func:`fig11_table`), ``primitive_rate``: the rate of the primitive the mesh is scored
    against in that table (NaN for the mustard bottle)."""
    import pandas as pd

    ref = {} if reference is None else dict(zip(reference.primitive, reference.rate))
    rows = []
    for mesh, t in trials.groupby("mesh", sort=False):
        k, n = int(t.success.sum()), len(t)
        prim = t.primitive.iloc[0]
        rows.append({"mesh": mesh, "primitive": prim, "trials": n, **rate_row(k, n),
                     **{f"predicted_{p}": int((t.predicted == p).sum()) for p in PRIMITIVES},
                     "predicted_nothing": int((t.predicted == "").sum()),
                     **({"primitive_rate": ref.get(prim, np.nan)} if reference is not None else {})})
    return pd.DataFrame(rows)


def failure_table(trials, by: str = "primitive"):
    """Failed trials counted per category (rows, :data:`FAILURES` order) and primitive
    (columns; ``by="mesh"``: per mesh, in the order the trials ran)."""
    import pandas as pd

    failed = trials[~trials.success.astype(bool)]
    columns = PRIMITIVES if by == "primitive" else list(dict.fromkeys(trials[by]))
    counts = {col: [int(((failed[by] == col) & (failed.failure == f)).sum()) for f in FAILURES]
              for col in columns}
    return pd.DataFrame(counts, index=pd.Index(FAILURES, name="failure"))


def first_outcomes(trials, net=None, cfg: TrialConfig = TrialConfig(), by: str = "mesh", tries: int = 3) -> dict:
    """Per mesh (``by``) of a mesh-trial table: its first lifted and its first failed trial,
    run again with snapshots in a fresh world.

    A trial depends on its seed alone, so the run repeats it. Should a rerun still end
    otherwise than the table says (it did while pybullet ordered contact pairs by the
    bodies a world had made before), the next trial of that kind is taken, up to
    ``tries``, so that a picture never shows another outcome than its place claims.

    Returns ``{mesh: {"lifted": TrialResult | None, "failed": TrialResult | None}}``
    (None: no trial of that kind, or none of the first ``tries`` repeated).
    """
    from .trial import run_mesh_trial

    def repeated(mesh, rows):
        for seed, failure in zip(rows.seed.iloc[:tries], rows.failure.iloc[:tries]):
            r = run_mesh_trial(int(seed), mesh, net, cfg, frames=True)
            if r.failure == ("" if pd.isna(failure) else str(failure)):
                return r
        return None

    import pandas as pd

    out = {}
    for mesh, g in trials.groupby(by, sort=False):
        ok = g.success.astype(bool)
        out[mesh] = {kind: repeated(mesh, rows) for kind, rows in (("lifted", g[ok]), ("failed", g[~ok]))}
    return out


def share_that_fits(n: int = 20000, cfg: TrialConfig = TrialConfig(), seed: int = 0) -> dict:
    """Per primitive, the share of the paper's size range whose narrowest rule grasp fits the hand.

    Drawn exactly as :func:`repro.scene.sample_shape` draws the approximation experiment's
    objects; ``fits`` means ``width <= opening - 2 clearance`` as in :func:`sample_object`.
    """
    rng = np.random.default_rng(seed)
    scfg, limit = cfg.scene_config(), cfg.opening - 2 * cfg.clearance
    out = {}
    for prim in PRIMITIVES:
        p = ObjectPrimitive[prim.upper()]
        w = [narrowest_width(p, sample_shape(rng, p, scfg)[0]) for _ in range(n)]
        out[prim] = float(np.mean(np.asarray(w) <= limit))
    return out


def run_setting(setting: str, n_per_primitive: int, net, cfg: TrialConfig, seed0: int = GRASP_TRIALS.start,
                progress: bool = True):
    """:func:`run_experiment` for one named setting: ``(Figure 11 table with a setting column, trials, frames)``."""
    trials, frames = run_experiment(n_per_primitive, net, cfg, seed0=seed0, progress=progress)
    table = fig11_table(trials)
    table.insert(1, "setting", setting)
    return table, trials, frames


def failure_examples(trials, frames, kinds=None, per_kind: int = 1) -> list:
    """``(title, frames)`` of up to ``per_kind`` failed trials of each failure kind in ``kinds`` (default: all)."""
    out, shown = [], {}
    by = "mesh" if "mesh" in trials else "primitive"
    for (prim, seed), shots in frames.items():
        row = trials[(trials[by] == prim) & (trials.seed == seed)]
        if row.empty or bool(row.success.iloc[0]):
            continue
        r = row.iloc[0]
        if (kinds is None or r.failure in kinds) and shown.get(r.failure, 0) < per_kind:
            shown[r.failure] = shown.get(r.failure, 0) + 1
            what = f"grasp: {r.surface}" if r.surface else f"extents {r.extents} m, not attempted"
            out.append((f"{prim}, seed {seed}: {r.failure} ({what})", shots))
    return out


def trial_summary(row: dict):
    """One trial (a :meth:`TrialResult.row`) as the book shows it: what the object was,
    what the method saw, the grasp executed and the outcome, in words and centimetres."""
    import pandas as pd

    from ..grasp import rule_name

    cm = lambda x: f"{100 * float(x):.1f} cm"  # noqa: E731
    size = " × ".join(f"{100 * float(x):.1f}" for x in str(row["extents"]).split()) + " cm"
    grasp = (f"on its {row['surface']}, {rule_name(row['rule'])}, {cm(row['width'])} wide"
             if row.get("surface") else "none executed")
    return pd.Series({"object": f"{row.get('mesh') or row['primitive']}, {size}",
                      "seen as": row["predicted"] or "nothing found",
                      "grasp": grasp,
                      "candidates tried": str(row["candidates_tried"]),
                      "outcome": f"lifted by {cm(row['lifted'])} and held" if row["success"] else row["failure"]},
                     name=f"trial {row['seed']}").to_frame()


SETTING_COLUMNS = ("*lifted*: the trials in which the hand lifted the object and held it, of all "
                   "trials; *rate*: that share with its 95 % Wilson interval in brackets; *paper*: "
                   "the paper's rate where it gives one; *failed: ...*: the failed trials by the "
                   "first thing that went wrong (only the kinds that occurred).")
"""What the columns of :func:`setting_summary` mean, for the caption of its table."""


def setting_summary(table, trials, by: str = "primitive"):
    """A grasp run as the book shows it: per primitive (or mesh), trials lifted, the rate with
    its 95 % Wilson interval and the paper's rate where it has one, then how many trials
    failed in each way (only the failure kinds that occurred).

    ``table`` is :func:`fig11_table` (or ``mesh_grasp_table``) of ``trials``.
    """
    import pandas as pd

    t = table.set_index(by)
    out = pd.DataFrame(index=t.index)
    out["lifted"] = [f"{int(s)} of {int(n)}" for s, n in zip(t.successes, t.trials)]
    out["rate (95 % interval)"] = [rate_text(r, lo, hi, digits=0) for r, lo, hi in zip(t.rate, t.ci_low, t.ci_high)]
    if "paper_rate" in t and t.paper_rate.notna().any():
        out["paper"] = [f"{100 * p:.1f} %" if p == p else "" for p in t.paper_rate]
    fails = failure_table(trials, by=by).T.reindex(out.index)
    fails = fails.loc[:, fails.sum() > 0]
    return pd.concat([out, fails.rename(columns=lambda f: f"failed: {f}")], axis=1).rename_axis(by)
