"""Choose chapter 9's training schedules on the mOSD learn split alone (a hold-out; the test split is never read).

Each fold holds out one learn scene in three (``learn[f::3]`` of the sorted names), trains
every schedule on the real segments of the other scenes (with chapter 3's simulated training
segments where the schedule uses them) and prints, per schedule, the share of held-out real
segments named right, the share of chapter 3's simulated validation segments named right,
and the training time. Schedules:

- ``scratch``: simulated + real from random weights, chapter 3's five epochs (the recipe before).
- ``warm:E:LR``: simulated + real for E epochs at peak learning rate LR, from chapter 3's network.
- ``real:E``: the real segments alone for E epochs from random weights.

Usage: ``.venv/bin/python scripts/real_training_holdout.py [--folds 0,1,2] SCHEDULE ...``
(chapter 3's network is trained first if it is not cached; a schedule takes 1-5 minutes on 2 cores).
"""

import argparse
import dataclasses
import time

import pandas as pd

from repro import network, training
from repro.data import mosd
from repro.data.segments import DataConfig, build_split, train_seed_list, val_seed_list
from repro.real_training import real_segments, with_real


def run(schedules, folds=(0,), data=DataConfig(), cfg=network.TrainConfig()) -> pd.DataFrame:
    """One row per fold and schedule: held-out real accuracy, simulated validation accuracy, seconds."""
    unknown = [s for s in schedules if s.split(":")[0] not in ("scratch", "warm", "real")]
    if unknown:                                    # before any training, not minutes into it
        raise SystemExit(f"unknown schedule {unknown[0]!r}: use scratch, warm:E:LR or real:E")
    learn = sorted(mosd.scenes("learn"))
    gs, ys, _ = build_split(train_seed_list(data), data, False)
    gv, yv, _ = build_split(val_seed_list(data), data, False)
    base = training.train_or_load(data, cfg, progress=False)[0]
    rows = []
    for f in folds:
        held = learn[f::3]
        ga, ya, _ = real_segments([s for s in learn if s not in held], data, progress=False)
        gb, yb, _ = real_segments(held, data, progress=False)
        g, y = with_real(gs, ys, ga, ya)
        for sched in ["chapter 3"] + list(schedules):
            kind, *arg = sched.split(":")
            t = time.perf_counter()
            if kind == "chapter 3":
                net = base
            elif kind == "real":
                net = network.train(ga, ya, dataclasses.replace(cfg, epochs=int(arg[0])), progress=False)[0]
            elif kind == "scratch":
                net = network.train(g, y, cfg, progress=False)[0]
            else:                                  # warm:E:LR
                net = network.train(g, y, dataclasses.replace(cfg, epochs=int(arg[0]), lr=float(arg[1])),
                                    progress=False, init=base)[0]
            seconds = time.perf_counter() - t
            rows.append({"fold": f, "schedule": sched, "held_out_scenes": len(held), "held_out_segments": len(yb),
                         "real_right": int((network.predict_proba(net, gb).argmax(1) == yb).sum()),
                         "simulated_val": float((network.predict_proba(net, gv).argmax(1) == yv).mean()),
                         "seconds": round(seconds, 1)})
            r = rows[-1]
            print(f"fold {f}  {sched:<14} {r['real_right']:3d}/{len(yb)} held-out real segments right, "
                  f"simulated validation {r['simulated_val']:.3f}, {seconds:.0f} s", flush=True)
    return pd.DataFrame(rows)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("schedules", nargs="+")
    ap.add_argument("--folds", default="0", help="which thirds to hold out, comma-separated (0, 1, 2)")
    a = ap.parse_args()
    t = run(a.schedules, [int(f) for f in a.folds.split(",")])
    print(t.groupby("schedule", sort=False).agg(real_right=("real_right", "sum"),
                                                segments=("held_out_segments", "sum"),
                                                simulated_val=("simulated_val", "mean"),
                                                seconds=("seconds", "mean")).to_string())
