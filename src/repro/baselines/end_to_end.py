"""The end-to-end baseline of the paper's Figure 8: 3D ShapeNets on whole objects.

Same voxelization (:mod:`repro.voxel`) and the same layers (:class:`repro.network.ShapeNets3D`)
as the proposed method, but the network sees each *object* (all its points, as found by
the segmentation's object split) and names its object primitive directly: three classes,
no surfaces, no fusion. Trained on the objects of the same training scenes as the
proposed network, with the same settings.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np

from .. import cache, network
from ..data.scans import map_scans, scans_key
from ..data.segments import DataConfig, train_seed_list, val_seed_list
from ..eval.matching import majority_truth
from ..segmentation import SegmentationWarning, segment
from ..voxel import voxelize


def object_grids(scan, seg, vox_cfg, min_points: int = 30):
    """``(labels, grids)`` of the found objects of one segmented scan."""
    pts = scan.points.reshape(-1, 3)
    lab = seg.object_label.ravel()
    labels, grids = [], []
    for o in range(seg.n_objects):
        m = lab == o
        if m.sum() >= min_points:
            labels.append(o)
            grids.append(voxelize(pts[m], vox_cfg))
    g = np.stack(grids) if grids else np.zeros((0,) + (vox_cfg.n,) * 3, np.uint8)
    return np.array(labels, int), g


def objects_key(seeds, cfg: DataConfig) -> cache.Key:
    """Cache key of the object data set of the scenes ``seeds`` (stage ``"objects"``)."""
    config = {"seeds": [int(s) for s in seeds], "min_points": cfg.min_points,
              "segmentation": dataclasses.asdict(cfg.segmentation), "voxel": dataclasses.asdict(cfg.voxel)}
    return cache.key("objects", config, [scans_key(cfg.scene)])


def labelled_objects(scan, cfg: DataConfig):
    """Grids and true object primitives of the estimated objects of one scan that have one."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan, cfg.segmentation)
    labels, g = object_grids(scan, seg, cfg.voxel, cfg.min_points)
    y = majority_truth(scan.labels["object_primitive"], seg.object_label, labels)
    return g[y >= 0], y[y >= 0]


def build(seeds, cfg: DataConfig, progress: bool = True):
    """Object grids and labels of the scenes ``seeds`` (cached under build/datasets; made in worker processes)."""
    seeds = [int(s) for s in seeds]

    def make():
        G, Y = zip(*map_scans(functools.partial(labelled_objects, cfg=cfg), seeds, cfg.scene,
                              progress=progress, desc="objects"))
        return {"grids": np.concatenate(G), "labels": np.concatenate(Y)}

    z = cache.load_or_make(objects_key(seeds, cfg), make, cache.save_arrays, cache.load_arrays)
    return z["grids"], z["labels"]


def network_key(data: DataConfig = DataConfig(), train_cfg: network.TrainConfig = network.TrainConfig()) -> cache.Key:
    """Cache key of the end-to-end network (stage ``"end-to-end-network"``)."""
    return cache.key("end-to-end-network", {"train": network.resolved_config(train_cfg)},
                     [objects_key(train_seed_list(data), data), objects_key(val_seed_list(data), data)])


def train_or_load(data: DataConfig = DataConfig(), train_cfg: network.TrainConfig = network.TrainConfig(),
                  progress: bool = True):
    """The end-to-end network (3 classes) for ``data``: cached, or trained now. Returns ``(net, history, val)``."""
    import pandas as pd

    val = build(val_seed_list(data), data, progress)

    def make():
        G, Y = build(train_seed_list(data), data, progress)
        net, history = network.train(G, Y, train_cfg, val=val if len(val[0]) else None, progress=progress,
                                     n_classes=3)
        net.meta = {"history": history, "n_train_objects": int(len(G))}
        return net

    net = cache.load_or_make(network_key(data, train_cfg), make, lambda n, tmp: network.save(n, tmp, n.meta),
                             network.load, suffix=".pt")
    return net, pd.DataFrame(net.meta.get("history", [])), val


def classify(net, scan, seg, vox_cfg) -> dict:
    """``{object label: object primitive index}`` of a segmented scan."""
    labels, g = object_grids(scan, seg, vox_cfg)
    p = network.predict_proba(net, g).argmax(1) if len(g) else np.zeros(0, int)
    return {int(o): int(c) for o, c in zip(labels, p)}
