"""Simulated scans by seed, cached: stage ``"scans"`` of :mod:`repro.cache`.

Seeds come from :mod:`repro.data.seeds` (training, validation and test scenes never share
one). A scan is made from its seed and the :class:`~repro.scene.SceneConfig` alone, so
the cache keeps one ``<seed>.npz`` per seed under the key of the configuration.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .. import cache as _cache      # (load_or_simulate's argument `cache` would shadow the name)
from .. import io
from ..scene import SceneConfig, config_to_dict, simulate


def scans_key(cfg: SceneConfig = SceneConfig()) -> _cache.Key:
    """Cache key of the scans made with ``cfg`` (stage ``"scans"`` of :mod:`repro.cache`)."""
    return _cache.key("scans", config_to_dict(cfg))


def scan_cache_dir(cfg: SceneConfig = SceneConfig()) -> Path:
    """Cache folder of the scans made with ``cfg`` (one ``<seed>.npz`` each)."""
    return _cache.path(scans_key(cfg), item="0").parent


def load_or_simulate(seeds, cfg: SceneConfig = SceneConfig(), cache: bool = True, progress: bool = True,
                     workers: int | None = None):
    """Yield one :class:`~repro.io.Scan` per seed, in the seeds' order, from the cache when it is there.

    The scans not in the cache are simulated (and written to it) by worker processes
    (:func:`repro.workers.imap`; one per core) while the caller works on the ones before;
    fewer than :data:`POOL_FROM` of them are made here (unless ``workers`` is given), where
    starting a pool would cost more.

    Parameters
    ----------
    seeds : iterable of int
    cfg : SceneConfig
    cache : bool
        Read and write ``build/scans/<config hash>/<seed>.npz``.
    progress : bool
        Show a progress bar.
    workers : int, optional
        Worker processes for the missing scans (default :func:`repro.workers.default_workers`).
    """
    from ..progress import bar
    from ..workers import imap

    seeds = [int(s) for s in seeds]
    k = scans_key(cfg)
    files = [_cache.path(k, item=str(s)) for s in seeds]
    missing = [not (cache and f.is_file()) for f in files]
    jobs = [(s, cfg, str(f) if cache else None) for s, f, m in zip(seeds, files, missing) if m]
    made = imap(simulate_and_store, jobs, workers, pool_from=POOL_FROM)
    try:
        for seed, f, m in bar(list(zip(seeds, files, missing)), desc="scans", enabled=progress):
            yield next(made) if m else _cached_or_made((seed, cfg, str(f)))
    finally:
        made.close()                                     # stops the pool when the caller stops early


def map_scans(func, seeds, cfg: SceneConfig = SceneConfig(), cache: bool = True, progress: bool = True,
              desc: str = "scans", workers: int | None = None, pool_from: int | None = None):
    """Yield ``func(scan)`` for the scan of every seed, in the seeds' order, computed in worker processes.

    Each worker reads its scan from the cache, or simulates it (and writes it there), then
    applies ``func``: the data sets made from many scans (segments, objects, features)
    go through here, so that the scans never travel between processes and both cores work.
    ``func`` must be picklable (a module-level function, or a :func:`functools.partial` of one)
    and its result small next to a scan. Fewer than ``pool_from`` seeds run here (unless
    ``workers`` is given).

    Parameters
    ----------
    func : callable
        ``func(scan) -> result``.
    seeds : iterable of int
    cfg : SceneConfig
    cache : bool
        Read and write the scans' cache (as :func:`load_or_simulate`).
    progress : bool
        Show a progress bar named ``desc``.
    workers : int, optional
        Worker processes (default :func:`repro.workers.default_workers`).
    pool_from : int, optional
        Fewest seeds worth starting the workers for (default :data:`MAP_POOL_FROM`; less
        where ``func`` itself takes seconds a scan).
    """
    from ..progress import bar
    from ..workers import imap

    seeds = [int(s) for s in seeds]
    k = scans_key(cfg)
    jobs = [(func, s, cfg, str(_cache.path(k, item=str(s))) if cache else None) for s in seeds]
    results = imap(_apply_to_scan, jobs, workers, pool_from=MAP_POOL_FROM if pool_from is None else int(pool_from))
    try:
        yield from bar(results, total=len(jobs), desc=desc, enabled=progress, mininterval=5.0)
    finally:
        results.close()


def _apply_to_scan(job):
    func, *scan_job = job
    return func(_cached_or_made(tuple(scan_job)))


def _cached_or_made(job) -> "io.Scan":
    """The scan of ``job = (seed, cfg, path)`` read from ``path``, or (missing, unreadable or
    ``path`` None) :func:`simulate_and_store`."""
    path = job[2]
    scan = _cache.read_or_discard(Path(path), io.load_scan) if path is not None else None
    return scan if scan is not None else simulate_and_store(job)


POOL_FROM = 8
"""Fewest missing scans that :func:`load_or_simulate` hands to worker processes (a scan and its
cache entry cost ~0.2 s, two workers take ~2 s to start)."""

MAP_POOL_FROM = 32
"""Fewest seeds that :func:`map_scans` hands to worker processes by default: their start (~2-3 s, the
segmentation's compiled kernels and the caller's imports) outweighs the gain on fewer
cached scans (measured here: 40 cached scans' objects 5.8 s in one process, 6.8 s in two)."""


def simulate_and_store(job) -> "io.Scan":
    """``simulate(seed, cfg)`` for ``job = (seed, cfg, path)``, written to ``path`` unless it is ``None``."""
    seed, cfg, path = job
    scan = simulate(seed, cfg)
    if path is not None:
        io.save_npz(scan, Path(path))
    return scan


def config_with(cfg: SceneConfig = SceneConfig(), **changes) -> SceneConfig:
    """A copy of ``cfg`` with some fields changed (``noise_enabled=False`` switches noise off)."""
    if "noise_enabled" in changes:
        changes["noise"] = dataclasses.replace(cfg.noise, enabled=bool(changes.pop("noise_enabled")))
    return dataclasses.replace(cfg, **changes)
