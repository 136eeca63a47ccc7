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
from ..scene import Renderer, SceneConfig, config_to_dict, simulate


def scans_key(cfg: SceneConfig = SceneConfig()) -> _cache.Key:
    """Cache key of the scans made with ``cfg`` (stage ``"scans"`` of :mod:`repro.cache`)."""
    return _cache.key("scans", config_to_dict(cfg))


def scan_cache_dir(cfg: SceneConfig = SceneConfig()) -> Path:
    """Cache folder of the scans made with ``cfg`` (one ``<seed>.npz`` each)."""
    return _cache.path(scans_key(cfg), item="0").parent


def load_or_simulate(seeds, cfg: SceneConfig = SceneConfig(), cache: bool = True, progress: bool = True):
    """Yield one :class:`~repro.io.Scan` per seed, from the cache when it is there.

    Parameters
    ----------
    seeds : iterable of int
    cfg : SceneConfig
    cache : bool
        Read and write ``build/scans/<config hash>/<seed>.npz``.
    progress : bool
        Show a progress bar.
    """
    from ..progress import bar

    seeds = list(seeds)
    k = scans_key(cfg)
    with Renderer() as renderer:
        for seed in bar(seeds, desc="scans", enabled=progress):
            f = _cache.path(k, item=str(int(seed)))
            scan = _cache.read_or_discard(f, io.load_scan) if cache else None
            if scan is None:
                scan = simulate(seed, cfg, renderer=renderer)
                if cache:
                    io.save_npz(scan, f)
            yield scan


def config_with(cfg: SceneConfig = SceneConfig(), **changes) -> SceneConfig:
    """A copy of ``cfg`` with some fields changed (``noise_enabled=False`` switches noise off)."""
    if "noise_enabled" in changes:
        changes["noise"] = dataclasses.replace(cfg.noise, enabled=bool(changes.pop("noise_enabled")))
    return dataclasses.replace(cfg, **changes)
