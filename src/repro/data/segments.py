"""The network's training data: voxelized step-2 segments of simulated training scenes.

Each segment found by :func:`repro.segmentation.segment` is labelled with the majority
ground-truth surface primitive of its points and voxelized (:mod:`repro.voxel`).
Training scenes come from :data:`repro.data.seeds.TRAIN`, validation scenes from
:data:`repro.data.seeds.VALIDATION`, so no test scene is ever seen in training. A data
set is cached as stage ``"segments"`` of :mod:`repro.cache`, under the scans' key.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import warnings
from io import StringIO

import numpy as np
import pandas as pd

from .. import cache
from ..scene import SceneConfig, config_to_dict
from ..segmentation import SegmentationConfig, SegmentationWarning, segment
from ..voxel import VoxelConfig, voxelize
from .seeds import TRAIN, VALIDATION
from .scans import map_scans, scans_key


@dataclasses.dataclass(frozen=True)
class DataConfig:
    """Which scenes and segments make a data set."""

    n_train_scenes: int = 150
    n_val_scenes: int = 60
    min_points: int = 30
    scene: SceneConfig = SceneConfig()
    segmentation: SegmentationConfig = SegmentationConfig()
    voxel: VoxelConfig = VoxelConfig()

    def __post_init__(self) -> None:
        if self.n_train_scenes < 1 or self.n_val_scenes < 0:
            raise ValueError("need at least one training scene and a non-negative number of validation scenes")
        train_seed_list(self), val_seed_list(self)          # raise when a range would be left

    def to_dict(self) -> dict:
        """JSON-friendly form (cache keys)."""
        d = dataclasses.asdict(self)
        d["scene"] = config_to_dict(self.scene)
        return json.loads(json.dumps(d, default=str))


def label_segments(labels: np.ndarray, surface_primitive: np.ndarray, ids: np.ndarray):
    """Majority ground-truth surface primitive and its share (purity) for each segment id."""
    lab, sp = np.asarray(labels).ravel(), np.asarray(surface_primitive).ravel()
    m = lab >= 0
    n = int(lab.max()) + 1 if m.any() else 0
    counts = np.zeros((max(n, 1), 5), np.int64)            # column 4: no ground truth (-1)
    np.add.at(counts, (lab[m], np.where(sp[m] >= 0, sp[m], 4)), 1)
    c = counts[ids]
    major = c.argmax(1)
    return np.where(major == 4, -1, major), c.max(1) / np.maximum(c.sum(1), 1)


def scan_segments(scan, seg_cfg: SegmentationConfig = SegmentationConfig(), vox_cfg: VoxelConfig = VoxelConfig(),
                  min_points: int = 30):
    """Segment one simulated scan and return its voxelized segments with labels and a table."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan, seg_cfg)
    lab = seg.segment_label.ravel()
    pts = scan.points.reshape(-1, 3)
    ids, counts = np.unique(lab[lab >= 0], return_counts=True)
    ids = ids[counts >= min_points]
    cls, purity = label_segments(lab, scan.labels["surface_primitive"], ids)
    obj = np.array([int(seg.object_label.ravel()[np.flatnonzero(lab == i)[0]]) for i in ids], np.int64)
    grids = np.stack([voxelize(pts[lab == i], vox_cfg) for i in ids]) if len(ids) else \
        np.zeros((0,) + (vox_cfg.n,) * 3, np.uint8)
    table = pd.DataFrame({"segment": ids, "object": obj, "points": counts[counts >= min_points],
                          "label": cls, "purity": purity})
    return grids, table, seg


def labelled_segment_arrays(named_scans, cfg: DataConfig) -> dict:
    """The labelled step-2 segments of ``(name, scan)`` pairs as a cache entry's arrays.

    ``grids``, ``labels`` and ``table`` (its JSON, with each segment's ``scene`` name): every
    segment of at least ``cfg.min_points`` points whose majority truth is a surface
    primitive, segmented and voxelized with ``cfg``'s settings (:func:`scan_segments`).
    """
    grids, tables = [], []
    for name, scan in named_scans:
        g, t, _ = scan_segments(scan, cfg.segmentation, cfg.voxel, cfg.min_points)
        t["scene"] = name
        keep = t.label.to_numpy() >= 0
        grids.append(g[keep])
        tables.append(t[keep])
    t = pd.concat(tables, ignore_index=True)
    return {"grids": np.concatenate(grids), "labels": t.label.to_numpy(np.int64), "table": np.array(t.to_json())}


def _labelled_segments(scan, cfg: DataConfig):
    """Grids and table rows of the segments of one scan that have a label (one job of :func:`build_split`)."""
    g, t, _ = scan_segments(scan, cfg.segmentation, cfg.voxel, cfg.min_points)
    t["scene"] = scan.meta["seed"]
    keep = t.label.to_numpy() >= 0
    return g[keep], t[keep]


def split_key(seeds, cfg: DataConfig) -> cache.Key:
    """Cache key of the segment data set of the scenes ``seeds`` (stage ``"segments"``)."""
    config = {"seeds": [int(s) for s in seeds], "min_points": cfg.min_points,
              "segmentation": dataclasses.asdict(cfg.segmentation), "voxel": dataclasses.asdict(cfg.voxel)}
    return cache.key("segments", config, [scans_key(cfg.scene)])


def build_split(seeds, cfg: DataConfig, progress: bool = True):
    """Voxel grids, labels and a per-segment table of the scenes with ``seeds`` (cached; made in worker processes)."""
    seeds = [int(s) for s in seeds]

    def make():
        made = list(map_scans(functools.partial(_labelled_segments, cfg=cfg), seeds, cfg.scene,
                              progress=progress, desc="segments"))
        grids, tables = zip(*made)
        table = pd.concat(tables, ignore_index=True)
        return {"grids": np.concatenate(grids), "labels": table.label.to_numpy(np.int64),
                "table": np.array(table.to_json())}

    z = cache.load_or_make(split_key(seeds, cfg), make, cache.save_arrays, cache.load_arrays)
    return z["grids"], z["labels"], pd.read_json(StringIO(str(z["table"])))


def train_seed_list(cfg: DataConfig) -> list[int]:
    """Training scene seeds (:data:`repro.data.seeds.TRAIN` from its start)."""
    return TRAIN.seeds(cfg.n_train_scenes)


def val_seed_list(cfg: DataConfig) -> list[int]:
    """Validation scene seeds (:data:`repro.data.seeds.VALIDATION` from its start)."""
    return VALIDATION.seeds(cfg.n_val_scenes)
