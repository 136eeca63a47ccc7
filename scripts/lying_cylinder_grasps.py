"""Why lying cylinders near the hand's width slip out of the JACO2 (issue 17's chips-can class),
on simulated cylinders only (the YCB meshes stay test-only).

Each trial puts one lying cylinder of the given diameter and length on the desk (random yaw
and position, seeded), grasps its true shape (``perception="ground_truth"``, so perception
plays no part) with chapter 8's additions (lying cylinders from above, sweep check, box
fallback) and lifts it. ``--fit-excess`` widens the diameter the grasp rules are given (as
a fitted cylinder a few millimetres too wide), not the object. Printed per diameter: how far
the tool may go past the top of the cylinder before the open fingers' V is narrower than the
diameter the rules were given (``Jaco2.insertion``), beside the radius, and per length how
many trials lifted the cylinder and the mean height its bottom was held at (the lift is 15 cm;
a trial counts from 10 cm).

Usage: ``.venv/bin/python scripts/lying_cylinder_grasps.py [--diameters 0.07,0.08,0.085,0.09]
[--lengths 0.12,0.24] [--trials 8] [--fit-excess 0.003]`` (about 2 s a trial on 2 cores).
"""

import argparse
import dataclasses

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from repro.primitives import ObjectPrimitive
from repro.scene import ObjectSpec
from repro.sim import trial
from repro.sim.settings import TrialConfig
from repro.sim.world import World

STREAM = 77
"""Random stream of these trials, apart from every chapter's."""


def lying_cylinder(seed: int, diameter: float, length: float) -> ObjectSpec:
    """A cylinder lying on the desk near the origin, its yaw and position drawn from ``seed``."""
    rng = np.random.default_rng([seed, STREAM])
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("zy", [rng.uniform(0, np.pi), np.pi / 2]).as_matrix()
    T[:3, 3] = [*rng.uniform(-0.04, 0.04, 2), diameter / 2]
    return ObjectSpec(ObjectPrimitive.CYLINDER, np.array([diameter, diameter, length]), T)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--diameters", default="0.07,0.08,0.085,0.09")
    ap.add_argument("--lengths", default="0.12,0.24")
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--fit-excess", type=float, default=0.0, help="metres added to the diameter the rules see")
    a = ap.parse_args()
    true_fit = trial.true_fit

    def widened(spec):
        fit = true_fit(spec)
        return dataclasses.replace(fit, extents=fit.extents + a.fit_excess * np.array([1.0, 1.0, 0.0]))

    trial.true_fit = widened
    cfg = TrialConfig(perception="ground_truth", lying_from_above=True, sweep_check=True, box_fallback=True)
    world = World(cfg)
    rows = []
    try:
        for d in map(float, a.diameters.split(",")):
            row = {"diameter (m)": d, "insertion (m)": round(world.arm.insertion(d + a.fit_excess), 4),
                   "radius (m)": d / 2}
            for length in map(float, a.lengths.split(",")):
                results = [trial.run_trial(s, ObjectPrimitive.CYLINDER, None, cfg, world=world,
                                           spec=lying_cylinder(s, d, length)) for s in range(a.trials)]
                row[f"lifted, {length:g} m long"] = f"{sum(r.success for r in results)}/{a.trials}"
                row[f"held at (m), {length:g} m long"] = round(float(np.mean([r.lifted for r in results])), 3)
            rows.append(row)
            print(f"diameter {d:g} m done", flush=True)
    finally:
        world.close()
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
