"""Does chapter 3's network do better on real scans when it learns from simulated first-Kinect scans?

Trains chapter 3's network (same scenes, segmentation, voxel grid and schedule) on scans of
the first-Kinect model (``repro.scene.with_sensor(..., "kinect1")``), at chapter 3's camera
distances and at mOSD's (0.6-1.3 m), and prints, for each and for chapter 3's Kinect V2
network, how many of the mOSD learn split's real segments it names right, per true surface
primitive, and its share right on the simulated validation scans of both sensors. None of
these networks sees a real scan, so the learn split is a fair yardstick; the test split is
never read.

Usage: ``.venv/bin/python scripts/first_kinect_training.py`` (about 4 minutes a network on 2
cores; each is cached under ``build/`` like chapter 3's).
"""

import dataclasses

import numpy as np

from repro import network, training
from repro.data import mosd
from repro.data.segments import DataConfig, build_split, val_seed_list
from repro.primitives import SurfacePrimitive
from repro.real_training import real_segments
from repro.scene import SceneConfig, with_sensor


def main() -> None:
    base = DataConfig()
    cfg = network.TrainConfig()
    grids, labels, _ = real_segments(mosd.scenes("learn"), base, progress=False)
    sets = {"Kinect V2 (chapter 3)": base,
            "first Kinect": dataclasses.replace(base, scene=with_sensor(SceneConfig(), "kinect1")),
            "first Kinect, 0.6-1.3 m": dataclasses.replace(base, scene=with_sensor(
                dataclasses.replace(SceneConfig(), distance=(0.6, 1.3)), "kinect1"))}
    val = {name: build_split(val_seed_list(d), d, progress=False)[:2] for name, d in list(sets.items())[:2]}
    names = [s.label for s in SurfacePrimitive]
    for name, data in sets.items():
        net = training.train_or_load(data, cfg, progress=False)[0]
        pred = network.predict_proba(net, grids).argmax(1)
        per = ", ".join(f"{names[c]} {int(((pred == c) & (labels == c)).sum())}/{int((labels == c).sum())}"
                        for c in np.unique(labels))
        sim = ", ".join(f"{v}: {(network.predict_proba(net, g).argmax(1) == y).mean():.3f}"
                        for v, (g, y) in val.items())
        print(f"{name:<26} {int((pred == labels).sum())}/{len(labels)} learn segments right ({per}); "
              f"simulated validation {sim}", flush=True)


if __name__ == "__main__":
    main()
