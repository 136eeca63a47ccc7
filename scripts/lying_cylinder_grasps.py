"""Why lying cylinders of about the hand's width slip out of the JACO2 (issue 17's chips-can
class), measured on simulated cylinders only (the YCB meshes stay test-only).

Each trial puts one lying cylinder of the given diameter and length on the desk (random yaw
and position, seeded), grasps it with chapter 8's four additions and lifts it 15 cm (a trial
counts when its bottom is held at 10 cm or more). ``--as`` says what the simulator and the
grasp rules get:

- ``true``: pybullet's own cylinder, grasped by the rules on its true shape (no scan, no
  network); ``--fit-excess`` widens the diameter the rules are given, as a fitted cylinder
  a few millimetres too wide would;
- ``network``: pybullet's own cylinder, scanned and approximated by chapter 3's network;
- ``mesh``: the same cylinder as a convex mesh of ``--sides`` flat sides (how every YCB
  object and every user's mesh reaches the simulator), scanned and approximated by the
  network as a user's mesh (``repro grasp --mesh``). Probes, not what the simulator does:
  ``--anchors`` gives the mesh friction anchors (they hold the mesh like pybullet's own
  cylinder, but make a trial's outcome depend on the trials run before it in the same
  world), ``--touching-contacts`` sets its contact-processing threshold to 0 (pybullet then
  keeps only the contacts where it touches; its default keeps every contact of the
  manifold), ``--margin`` its collision margin (default: pybullet's, 1 mm).

Printed per diameter: how far the tool may go past the top of the cylinder before the open
fingers' V is narrower than the diameter the rules get (``Jaco2.insertion``), beside the
radius, and per length the trials lifted and the mean height the bottom was held at.

Usage: ``.venv/bin/python scripts/lying_cylinder_grasps.py [--as true|network|mesh]
[--diameters 0.07,0.08,0.085,0.09] [--lengths 0.12,0.24] [--trials 8] [--fit-excess 0.003]
[--sides 36] [--anchors] [--touching-contacts] [--margin 0]`` (2 to 4 s a trial on
2 cores; ``network`` and ``mesh`` need the cached network of chapter 3).
"""

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from repro import paths
from repro.primitives import ObjectPrimitive
from repro.scene import ObjectSpec
from repro.sim import trial
from repro.sim import world as sim_world
from repro.sim.settings import TrialConfig
from repro.user_mesh import load_mesh_file

STREAM = 77
"""Random stream of these trials, apart from every chapter's."""


def lying_cylinder(seed: int, diameter: float, length: float) -> ObjectSpec:
    """A cylinder lying on the desk near the origin, its yaw and position drawn from ``seed``."""
    rng = np.random.default_rng([seed, STREAM])
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("zy", [rng.uniform(0, np.pi), np.pi / 2]).as_matrix()
    T[:3, 3] = [*rng.uniform(-0.04, 0.04, 2), diameter / 2]
    return ObjectSpec(ObjectPrimitive.CYLINDER, np.array([diameter, diameter, length]), T)


def prism_file(diameter: float, length: float, sides: int, folder: Path) -> Path:
    """A closed convex prism of ``sides`` flat sides around the z axis (a cylinder as a mesh), as an OBJ file."""
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.column_stack([diameter / 2 * np.cos(a), diameter / 2 * np.sin(a)])
    v = np.vstack([np.column_stack([ring, np.zeros(sides)]), np.column_stack([ring, np.full(sides, length)]),
                   [[0, 0, 0], [0, 0, length]]])
    f = []
    for i in range(sides):
        j = (i + 1) % sides
        f += [(i, j, sides + j), (i, sides + j, sides + i), (2 * sides, j, i), (2 * sides + 1, sides + i, sides + j)]
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"prism-{sides}-{diameter:g}-{length:g}.obj"
    out.write_text("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in v)
                   + "".join(f"f {i + 1} {j + 1} {k + 1}\n" for i, j, k in f))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--as", dest="kind", choices=("true", "network", "mesh"), default="true")
    ap.add_argument("--diameters", default="0.07,0.08,0.085,0.09")
    ap.add_argument("--lengths", default="0.12,0.24")
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--fit-excess", type=float, default=0.0, help="with --as true: metres added to the diameter the rules get")
    ap.add_argument("--sides", type=int, default=36, help="with --as mesh: flat sides of the prism")
    ap.add_argument("--margin", type=float, default=None, help="with --as mesh: pybullet collision margin (m)")
    ap.add_argument("--anchors", action="store_true", help="with --as mesh: friction anchors on the mesh")
    ap.add_argument("--touching-contacts", action="store_true",
                    help="with --as mesh: contact-processing threshold 0 for the mesh (touching contacts only)")
    a = ap.parse_args()
    if a.fit_excess and a.kind != "true":
        ap.error("--fit-excess needs --as true")
    if (a.margin is not None or a.anchors or a.touching_contacts) and a.kind != "mesh":
        ap.error("--margin, --anchors and --touching-contacts need --as mesh")

    true_fit = trial.true_fit

    def widened(spec):
        fit = true_fit(spec)
        return dataclasses.replace(fit, extents=fit.extents + a.fit_excess * np.array([1.0, 1.0, 0.0]))

    trial.true_fit = widened
    contact = {**({"collisionMargin": a.margin} if a.margin is not None else {}),
               **({"contactProcessingThreshold": 0.0} if a.touching_contacts else {}),
               **({"frictionAnchor": 1} if a.anchors else {})}
    if contact:
        place = sim_world.World.place

        def with_contact(self, thing):
            body = place(self, thing)
            self.client.changeDynamics(body, -1, **contact)
            return body

        sim_world.World.place = with_contact
    cfg = TrialConfig(perception="ground_truth" if a.kind == "true" else "network", lying_from_above=True,
                      sweep_check=True, box_fallback=True, points_fallback=True)
    world = sim_world.World(cfg)
    folder = paths.build_dir() / "development-meshes"

    def trials(d, length):
        if a.kind != "mesh":
            return [trial.run_trial(s, ObjectPrimitive.CYLINDER, None, cfg, world=world,
                                    spec=lying_cylinder(s, d, length)) for s in range(a.trials)]
        mesh = load_mesh_file(prism_file(d, length, a.sides, folder), "cylinder")
        return [trial.run_mesh_trial(s, mesh, None, cfg, world=world, lying_share=1.0) for s in range(a.trials)]

    rows = []
    try:
        for d in map(float, a.diameters.split(",")):
            row = {"diameter (m)": d, "insertion (m)": round(world.arm.insertion(d + a.fit_excess), 4),
                   "radius (m)": d / 2}
            for length in map(float, a.lengths.split(",")):
                results = trials(d, length)
                row[f"lifted, {length:g} m long"] = f"{sum(r.success for r in results)}/{a.trials}"
                row[f"held at (m), {length:g} m long"] = round(float(np.mean([r.lifted for r in results])), 3)
            rows.append(row)
            print(f"diameter {d:g} m done", flush=True)
    finally:
        world.close()
    print(f"as {a.kind}" + (f", {a.sides} sides" if a.kind == "mesh" else "")
          + (f", collision margin {a.margin:g} m" if a.margin is not None else "")
          + (", touching contacts only" if a.touching_contacts else "")
          + (", friction anchors" if a.anchors else ""))
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
