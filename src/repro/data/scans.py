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
    fewer than :data:`POOL_FROM` of them are made here, where starting a pool would cost more.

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
    made = imap(simulate_and_store, jobs, workers if len(jobs) >= POOL_FROM else 1)
    try:
        for seed, f, m in bar(list(zip(seeds, files, missing)), desc="scans", enabled=progress):
            scan = next(made) if m else _cache.read_or_discard(f, io.load_scan)
            if scan is None:                             # an unreadable entry, just removed
                scan = simulate_and_store((seed, cfg, str(f)))
            yield scan
    finally:
        made.close()                                     # stops the pool when the caller stops early


POOL_FROM = 8
"""Fewest missing scans that :func:`load_or_simulate` hands to worker processes."""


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
