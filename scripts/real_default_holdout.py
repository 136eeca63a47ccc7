"""Choose ``repro approximate``'s setting for real recordings on the mOSD learn split alone (the test split is never read).

A three-fold hold-out: each fold holds out one learn scene in three (``learn[f::3]`` of the
sorted names, as ``scripts/real_training_holdout.py``). For each step-2 angle, a network is
trained on the real segments of the other learn scenes at that angle (``real``: alone,
:data:`repro.real_training.REAL_ONLY_EPOCHS` epochs; ``both``: with chapter 3's simulated
training segments, :data:`repro.real_training.REAL_REPEAT` times each real one, chapter 3's
epochs) and scored, with chapter 3's network beside it, on the objects of the held-out
scenes: object primitives named right, with the paper's Euclidean clustering and with our
convexity split with stack cuts. The sums over the folds are printed at the end.

Usage: ``.venv/bin/python scripts/real_default_holdout.py [--angles 10,20] [--sets real,both]``
(about 4 minutes per angle on 2 cores for ``real``, 10 more for ``both``).
"""

import argparse
import dataclasses

import pandas as pd

from repro import network, training
from repro.data import mosd
from repro.data.segments import DataConfig, build_split, train_seed_list
from repro.pipeline import PipelineConfig
from repro.real_experiment import labelled_scan, proposed_object_labels, shapes
from repro.real_training import REAL_ONLY_EPOCHS, real_segments, with_real

SPLITS = {"euclidean": "euclidean", "convexity": "convexity+stacks"}


def run(angles=(10.0, 20.0), sets=("real",), data=DataConfig(), cfg=network.TrainConfig()) -> pd.DataFrame:
    """One row per fold, angle, network and object split: held-out objects and those named right."""
    unknown = [s for s in sets if s not in ("real", "both")]
    if unknown:
        raise SystemExit(f"unknown training set {unknown[0]!r}: use real or both")
    learn, table = sorted(mosd.scenes("learn")), shapes()
    base = training.train_or_load(data, cfg, progress=False)[0]
    sim = build_split(train_seed_list(data), data, False)[:2] if "both" in sets else None
    rows = []
    for f in range(3):
        held = learn[f::3]
        scans = [labelled_scan(s, table) for s in held]      # the truth; the table plane is the same at any angle
        truth = [o["primitive"] for s in scans for o in s.meta["objects"]]
        for angle in angles:
            seg = dataclasses.replace(data.segmentation, boundary_angle=float(angle))
            d = dataclasses.replace(data, segmentation=seg)
            g, y, _ = real_segments([s for s in learn if s not in held], d, progress=False)
            nets = {"chapter 3": base}
            if "real" in sets:
                nets["real"] = network.train(g, y, dataclasses.replace(cfg, epochs=REAL_ONLY_EPOCHS), progress=False)[0]
            if "both" in sets:
                nets["both"] = network.train(*with_real(*sim, g, y), cfg, progress=False)[0]
            for split, name in SPLITS.items():
                s_cfg = dataclasses.replace(seg, object_split=name)
                for which, net in nets.items():
                    got = proposed_object_labels(scans, net, PipelineConfig(segmentation=s_cfg))
                    rows.append({"fold": f, "angle": float(angle), "network": which, "split": split,
                                 "objects": len(truth), "right": int(sum(p == t for p, t in zip(got, truth)))})
                    print(f"fold {f}  {angle:4.0f}°  {which:<9} {split:<9} {rows[-1]['right']:3d}/{len(truth)}",
                          flush=True)
    return pd.DataFrame(rows)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--angles", default="10,20", help="step 2's boundary angles, degrees, comma-separated")
    ap.add_argument("--sets", default="real", help="networks to train per fold: real, both (comma-separated)")
    a = ap.parse_args()
    t = run([float(x) for x in a.angles.split(",")], a.sets.split(","))
    print(t.groupby(["angle", "network", "split"], sort=False)[["right", "objects"]].sum().to_string())
