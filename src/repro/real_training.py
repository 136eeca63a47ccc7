"""Surface networks that learn from real segments: the mOSD learn split's, alone or with the simulated ones.

Chapter 9 compares three networks on the real test split: chapter 3's (simulated Kinect V2
scans only), one trained on the learn split's real segments alone, and one trained on
both. The segments are the step-2 segments of the learn scenes with the surface ground
truth of :func:`repro.real_experiment.surface_truth`; the test split is never seen. The
network trained on real segments alone, at step 2's angle and the desk's band for real
recordings (:data:`REAL_SCAN_ANGLE`, :data:`REAL_SCAN_BAND`), is ``repro approximate``'s default on
them (:func:`default_real_model`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .data import mosd
from .real_experiment import SHAPES_FILE, labelled_scan, shapes


TRAINING_SETS = ("simulated", "real", "simulated + real")
"""What a surface network learnt from: chapter 3's simulated segments, the learn split's real segments, or both."""

REAL_REPEAT = 4
"""In ``simulated + real`` each real segment is shown this many times per epoch (158 real against
2,725 simulated segments would otherwise barely move the network)."""

REAL_ONLY_EPOCHS = 40
"""Epochs of the network that learns from real segments alone: with ~160 segments, 5 epochs are 15 steps."""


def with_real(sim_grids: np.ndarray, sim_labels: np.ndarray, real_grids: np.ndarray, real_labels: np.ndarray):
    """The training set of ``simulated + real``: the simulated segments and each real one :data:`REAL_REPEAT` times."""
    return (np.concatenate([sim_grids] + [real_grids] * REAL_REPEAT),
            np.concatenate([sim_labels] + [real_labels] * REAL_REPEAT))


def _data_version() -> dict:
    """What the real training data depend on: our shape labels and the compact copy's checks."""
    import hashlib

    folder = mosd.data_folder()
    return {name: hashlib.sha256((folder / name).read_bytes()).hexdigest()[:16]
            for name in (SHAPES_FILE, "checks.json")}


def segments_key(scenes, cfg) -> "cache.Key":
    """Cache key of the labelled real segments of ``scenes`` (stage ``"real-segments"``)."""
    import dataclasses

    from . import cache

    return cache.key("real-segments", {"scenes": list(scenes), "min_points": cfg.min_points,
                                       "segmentation": dataclasses.asdict(cfg.segmentation),
                                       "voxel": dataclasses.asdict(cfg.voxel), "data": _data_version()})


def real_segments(scenes, cfg=None, progress: bool = True):
    """Voxel grids, labels and a per-segment table of the labelled segments of real ``scenes`` (cached).

    Every step-2 segment of at least ``cfg.min_points`` points whose majority truth
    (:func:`surface_truth`) is a surface primitive, voxelized as the network sees it;
    ``cfg`` is a :class:`repro.data.segments.DataConfig` (its segmentation, voxel grid
    and minimum size; the scene settings do not apply).
    """
    from io import StringIO

    from . import cache
    from .data.segments import DataConfig, labelled_segment_arrays
    from .progress import bar

    cfg = cfg or DataConfig()
    scenes = list(scenes)

    def make():
        table = shapes()
        return labelled_segment_arrays(((s, labelled_scan(s, table, cfg.segmentation))
                                        for s in bar(scenes, desc="real segments", enabled=progress,
                                                     mininterval=5.0)), cfg)

    z = cache.load_or_make(segments_key(scenes, cfg), make, cache.save_arrays, cache.load_arrays)
    return z["grids"], z["labels"], pd.read_json(StringIO(str(z["table"])))


def network_key(training_set: str, data=None, train_cfg=None, real_only_epochs: int = REAL_ONLY_EPOCHS):
    """Cache key of the network :func:`train_on` makes for ``training_set`` (not ``simulated``: that is
    :func:`repro.training.network_key`)."""
    import dataclasses

    from . import cache, network
    from .data.segments import DataConfig, split_key, train_seed_list

    data = data or DataConfig()
    train_cfg = train_cfg or network.TrainConfig()
    if training_set not in TRAINING_SETS[1:]:
        raise ValueError(f"training_set must be one of {TRAINING_SETS}, got {training_set!r}")
    cfg = dataclasses.replace(train_cfg, epochs=real_only_epochs) if training_set == "real" else train_cfg
    parents = [segments_key(mosd.scenes("learn"), data)]
    if training_set != "real":
        parents.insert(0, split_key(train_seed_list(data), data))
    return cache.key("real-surface-network", {"set": training_set, "repeat": REAL_REPEAT,
                                              "train": network.resolved_config(cfg)}, parents), cfg


def train_on(training_set: str, data=None, train_cfg=None, progress: bool = True,
             real_only_epochs: int = REAL_ONLY_EPOCHS):
    """The surface network that learnt from ``training_set`` (one of :data:`TRAINING_SETS`), cached.

    ``simulated`` is chapter 3's network (:func:`repro.training.train_or_load` with
    ``data`` and ``train_cfg``). ``real`` learns from the learn split's real segments
    alone (``real_only_epochs`` epochs), ``simulated + real`` from chapter 3's
    training segments and the real ones (:data:`REAL_REPEAT` times each), with
    ``train_cfg``'s other settings. The test split is never seen.
    """
    from . import cache, network
    from .data.segments import DataConfig, build_split, train_seed_list
    from .training import train_or_load

    data = data or DataConfig()
    train_cfg = train_cfg or network.TrainConfig()
    if training_set not in TRAINING_SETS:
        raise ValueError(f"training_set must be one of {TRAINING_SETS}, got {training_set!r}")
    if training_set == "simulated":
        return train_or_load(data, train_cfg, progress=progress)[0]
    k, cfg = network_key(training_set, data, train_cfg, real_only_epochs)

    def make():
        learn = mosd.scenes("learn")
        g, y, _ = real_segments(learn, data, progress)
        if training_set != "real":
            gs, ys, _ = build_split(train_seed_list(data), data, progress)
            g, y = with_real(gs, ys, g, y)
        net, history = network.train(g, y, cfg, progress=progress)
        net.meta = {"history": history, "training_set": training_set, "train": network.resolved_config(cfg),
                    "n_train_segments": int(len(g))}
        return net

    net = cache.load_or_make(k, make, lambda n, tmp: network.save(n, tmp, n.meta), network.load, suffix=".pt")
    net.meta["cache_key"] = [k.stage, k.digest]
    return net


FOR_REAL_SCANS = "real"
"""The training set of the network for real recordings (``repro approximate``'s default on
them): the learn split's real segments alone, at step 2's angle :data:`REAL_SCAN_ANGLE` and the
desk's band :data:`REAL_SCAN_BAND`. In a three-fold hold-out on the learn split
(``scripts/real_default_holdout.py``, run when the band was still chapter 2's 8 mm) it names more
held-out objects right than chapter 3's network at that angle, and as many, give or take one,
as a network trained on simulated and real segments at it, which takes five times as long to
train; chapter 9 reports it on the test split."""

REAL_SCAN_ANGLE = 10.0
"""Step 2's boundary angle (degrees) on real Kinect recordings: the angle chapter 9's sweep
chooses on the mOSD learn split (:func:`repro.real_experiment.choose_step2_angle`); chapter 2's
20 degrees were chosen on simulated Kinect V2 scans, whose normals are less noisy. Chapter 9
checks that its sweep still chooses this angle and says so where it does not."""

REAL_SCAN_BAND = 0.0035
"""The desk's band (metres, ``SegmentationConfig.plane_distance``) on real first-Kinect recordings:
the band chapter 2's sweep chooses on the mOSD learn split (:func:`repro.eval.objects.chosen_setting`
over ``results/object_split_bands.csv``; a test checks the two agree). Chapter 2's 8 mm were chosen
on simulated Kinect V2 scans, whose desk is noisier; at 8 mm the recordings lose the lowest
millimetres of every flat object to the desk."""

TRAIN_REAL_MINUTES = "about 5 minutes on 2 cores"


def real_scan_segmentation(segmentation=None, support_band: float | None = REAL_SCAN_BAND):
    """``segmentation`` (default :class:`repro.segmentation.SegmentationConfig`) with step 2 at
    :data:`REAL_SCAN_ANGLE` and the desk's band at ``support_band`` (metres; ``None`` keeps
    ``segmentation``'s own, which chapter 9's earlier rows use)."""
    import dataclasses

    from .segmentation import SegmentationConfig

    segmentation = segmentation or SegmentationConfig()
    band = segmentation.plane_distance if support_band is None else support_band
    return dataclasses.replace(segmentation, boundary_angle=REAL_SCAN_ANGLE, plane_distance=band)


def real_scan_data(data=None, support_band: float | None = REAL_SCAN_BAND):
    """``data`` (default :class:`repro.data.segments.DataConfig`) with its segmentation set for real
    recordings (:func:`real_scan_segmentation`): what the network for real recordings learns from."""
    import dataclasses

    from .data.segments import DataConfig

    data = data or DataConfig()
    return dataclasses.replace(data, segmentation=real_scan_segmentation(data.segmentation, support_band))


def default_real_model(train: bool = False):
    """The network for real recordings (:data:`FOR_REAL_SCANS` at :data:`REAL_SCAN_ANGLE` and
    :data:`REAL_SCAN_BAND`), as cached by
    ``repro train --real`` or chapter 9.

    Raises
    ------
    repro.pipeline.NoTrainedModel
        Not cached and ``train`` is false: nothing trains without being asked to.
    """
    from . import cache
    from .pipeline import NoTrainedModel

    data = real_scan_data()
    k, _ = network_key(FOR_REAL_SCANS, data)
    if not train and not cache.path(k, ".pt").is_file():
        raise NoTrainedModel(f"no network trained on real segments in {cache.path(k, '.pt').parent}: run "
                             f"`repro train --real` first ({TRAIN_REAL_MINUTES}), or pass --network simulated "
                             f"or --model FILE")
    return train_on(FOR_REAL_SCANS, data)
