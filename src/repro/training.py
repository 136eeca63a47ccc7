"""The surface network of the book: trained on a segment data set, or loaded from the cache.

The data come from :mod:`repro.data.segments`; the network and its training loop from
:mod:`repro.network`. The trained weights are stage ``"surface-network"`` of
:mod:`repro.cache`, keyed by the resolved training settings and the keys of the training
and validation data sets.
"""

from __future__ import annotations

import pandas as pd

from . import cache, network
from .data.segments import DataConfig, build_split, split_key, train_seed_list, val_seed_list


def network_key(data: DataConfig = DataConfig(), train_cfg: network.TrainConfig = network.TrainConfig()) -> cache.Key:
    """Cache key of the surface network trained on ``data`` with ``train_cfg`` (stage ``"surface-network"``)."""
    return cache.key("surface-network", {"train": network.resolved_config(train_cfg)},
                     [split_key(train_seed_list(data), data), split_key(val_seed_list(data), data)])


def model_file(data: DataConfig = DataConfig(), train_cfg: network.TrainConfig = network.TrainConfig()):
    """Where :func:`train_or_load` keeps the network for ``data`` and ``train_cfg`` (it may not exist yet)."""
    return cache.path(network_key(data, train_cfg), ".pt")


def train_or_load(data: DataConfig = DataConfig(), train_cfg: network.TrainConfig = network.TrainConfig(),
                  progress: bool = True, retrain: bool = False):
    """The trained network for ``data`` and ``train_cfg``: from the cache, or trained now.

    Returns
    -------
    net : ShapeNets3D
    history : pandas.DataFrame (one row per epoch)
    val : tuple (grids, labels, table) of the validation split
    """
    val = build_split(val_seed_list(data), data, progress)

    def make():
        grids, labels, _ = build_split(train_seed_list(data), data, progress)
        net, history = network.train(grids, labels, train_cfg, val=val[:2] if len(val[0]) else None,
                                     progress=progress)
        net.meta = {"history": history, "data": data.to_dict(), "train": network.resolved_config(train_cfg),
                    "n_train_segments": int(len(grids))}
        return net

    k = network_key(data, train_cfg)
    net = cache.load_or_make(k, make, lambda n, tmp: network.save(n, tmp, n.meta), network.load, suffix=".pt",
                             rebuild=retrain)
    net.meta["cache_key"] = [k.stage, k.digest]          # what this network is, for the stages made from it
    return net, pd.DataFrame(net.meta.get("history", [])), val
