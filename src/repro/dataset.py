"""Data sets of simulated scans: seeds, caching and the statistics of chapter 1.

Seeds: scene seeds below :data:`TEST_SEED_BASE` are for training and validation; the
test scenes of the experiments use seeds from :data:`TEST_SEED_BASE` on, so no test
scene is ever trained or tuned on.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from . import cache as _cache      # (load_or_simulate's argument `cache` would shadow the name)
from . import io
from .primitives import ObjectPrimitive, SurfacePrimitive
from .scene import Renderer, SceneConfig, config_to_dict, simulate

TEST_SEED_BASE = 1_000_000
"""Test scenes use seeds ``TEST_SEED_BASE + i``; training seeds stay below it."""


def test_seeds(n: int = 30) -> list[int]:
    """Seeds of the paper-sized test set (30 scenes by default)."""
    return [TEST_SEED_BASE + i for i in range(n)]


def train_seeds(n: int, start: int = 0) -> list[int]:
    """``n`` training seeds from ``start`` (all below :data:`TEST_SEED_BASE`)."""
    if start < 0 or start + n > TEST_SEED_BASE:
        raise ValueError(f"training seeds must stay in [0, {TEST_SEED_BASE})")
    return list(range(start, start + n))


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
    from .progress import bar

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


def surface_table(scan: io.Scan, scene: int | None = None) -> pd.DataFrame:
    """One row per visible true surface: object, surface, primitives and pixel count."""
    lab = scan.labels
    sid = lab["surface_id"].ravel()
    m = sid >= 0
    ids, first, counts = np.unique(sid[m], return_index=True, return_counts=True)
    obj = lab["object_id"].ravel()[m][first]
    sp = lab["surface_primitive"].ravel()[m][first]
    op = lab["object_primitive"].ravel()[m][first]
    return pd.DataFrame({
        "scene": scene if scene is not None else scan.meta.get("seed", -1),
        "object_id": obj, "surface_id": ids,
        "object_primitive": [ObjectPrimitive(int(x)).label for x in op],
        "surface_primitive": [SurfacePrimitive(int(x)).label for x in sp],
        "pixels": counts,
    })


def surface_statistics(scans) -> pd.DataFrame:
    """Concatenated :func:`surface_table` of many scans."""
    return pd.concat([surface_table(s) for s in scans], ignore_index=True)


def summarize(surfaces: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Pixels per object (by object primitive) and per surface (by surface primitive).

    Returns
    -------
    objects, surfaces : pandas.DataFrame
        Count, median, 10th and 90th percentile of pixels, and visible surfaces per object.
    """
    per_obj = surfaces.groupby(["scene", "object_id", "object_primitive"], as_index=False).agg(
        pixels=("pixels", "sum"), surfaces=("surface_id", "size"))

    def stats(df, key):
        g = df.groupby(key)
        out = pd.DataFrame({"count": g.size(), "median_pixels": g["pixels"].median(),
                            "p10_pixels": g["pixels"].quantile(0.1), "p90_pixels": g["pixels"].quantile(0.9)})
        return out

    o = stats(per_obj, "object_primitive")
    o["mean_visible_surfaces"] = per_obj.groupby("object_primitive")["surfaces"].mean()
    return o.reset_index(), stats(surfaces, "surface_primitive").reset_index()


def config_with(cfg: SceneConfig = SceneConfig(), **changes) -> SceneConfig:
    """A copy of ``cfg`` with some fields changed (``noise_enabled=False`` switches noise off)."""
    if "noise_enabled" in changes:
        changes["noise"] = dataclasses.replace(cfg.noise, enabled=bool(changes.pop("noise_enabled")))
    return dataclasses.replace(cfg, **changes)
