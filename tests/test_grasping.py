import numpy as np
import pytest

from repro.primitives import ObjectPrimitive
from repro.scene import ObjectSpec
from repro.sim import experiment, settings, trial
from repro.sim import world as sim_world
from repro.sim import planning
from repro.sim.robot import FINGER_JOINTS, HOME, TIP_JOINTS, Jaco2, measure_opening, new_client


@pytest.fixture(scope="module")
def world():
    with sim_world.World(settings.TrialConfig(perception="ground_truth")) as w:
        yield w


def box_on_desk(extents, yaw=0.3, xy=(0.0, 0.0)):
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = [xy[0], xy[1], extents[2] / 2]
    return ObjectSpec(ObjectPrimitive.HEXAHEDRON, np.asarray(extents, float), T)


def test_fingers_are_actuated_with_the_urdf_limits():
    c = new_client()
    try:
        arm = Jaco2(c)
        for j, hi in zip(FINGER_JOINTS + TIP_JOINTS, (1.51, 1.51, 2.0, 2.0)):
            info = c.getJointInfo(arm.body, j)
            assert info[2] == c.JOINT_REVOLUTE and info[8] == 0.0 and info[9] == pytest.approx(hi)
    finally:
        c.disconnect()


def test_measured_opening_is_the_jaco2_two_finger_gap():
    assert 0.10 < measure_opening() < 0.14


def test_ik_reaches_a_top_down_pose_within_limits(world):
    R = trial.tool_rotation([0, 0, -1], [0, 1, 0])
    q = world.arm.ik([0.0, 0.05, 0.15], R, seed=HOME, seeds=())
    assert q is not None
    assert np.all(q >= world.arm.lower) and np.all(q <= world.arm.upper)
    world.arm.set_kinematic(q)
    p, Rn = world.arm.tool_pose()
    world.arm.set_kinematic(HOME)
    assert np.linalg.norm(p - [0.0, 0.05, 0.15]) < 3e-3 and np.allclose(Rn, R, atol=0.03)


def test_planner_path_is_collision_free_and_ends_at_the_goal(world):
    R = trial.tool_rotation([0, 0, -1], [0, 1, 0])
    world.place(sim_world.PrimitiveObject(box_on_desk((0.08, 0.10, 0.10))))
    goal = world.arm.ik([0.0, 0.0, 0.30], R, seed=HOME)
    path = planning.plan(world.arm, HOME, goal, [world.desk, world.object])
    assert np.allclose(path[0], HOME) and np.allclose(path[-1], goal)
    assert all(planning.state_valid(world.arm, q, [world.desk, world.object], 0.0) for q in path)
    world.arm.set_kinematic(HOME)


def test_a_plan_depends_on_its_inputs_not_on_the_plans_before_it():
    """OMPL seeds each generator it creates from one process-wide sequence; every plan
    restarts that sequence, so a trial's path is the same whichever trials its worker ran
    before (it was not: the no-desk-check table moved with the worker schedule)."""
    from ompl import util as ou

    planning._ompl(1)
    first = ou.RNG().uniform01()               # what the plan's first generator draws
    for _ in range(3):
        ou.RNG().uniform01()                   # generators of earlier plans in this process
    planning._ompl(1)
    assert ou.RNG().uniform01() == first


def test_planner_refuses_a_goal_inside_the_desk(world):
    R = trial.tool_rotation([0, 0, -1], [0, 1, 0])
    q = world.arm.ik([0.0, 0.0, 0.0], R, seed=HOME)      # tool origin on the desk top: fingertips in it
    assert q is not None
    with pytest.raises(planning.PlanningError, match="goal configuration is in collision"):
        planning.plan(world.arm, HOME, q, [world.desk])


def test_mid_sized_box_is_grasped_and_lifted(world):
    cfg = settings.TrialConfig(perception="ground_truth")
    r = trial.run_trial(0, "hexahedron", cfg=cfg, world=world, spec=box_on_desk((0.08, 0.10, 0.10)))
    assert r.success, r.failure
    assert r.lifted >= 0.10
    assert r.grasp["surface"] == "+z face"


def test_box_wider_than_the_opening_is_reported_not_attempted(world):
    cfg = settings.TrialConfig(perception="ground_truth")
    r = trial.run_trial(0, "hexahedron", cfg=cfg, world=world, spec=box_on_desk((0.20, 0.22, 0.10)))
    assert not r.success and r.failure == "wider than the opening"
    assert r.grasp is None and r.candidates_tried == 0


def test_same_seed_same_outcome(world):
    cfg = settings.TrialConfig(perception="ground_truth")
    a = trial.run_trial(5, "cylinder", cfg=cfg, world=world).row()
    b = trial.run_trial(5, "cylinder", cfg=cfg).row()                  # a fresh world
    for k in ("success", "failure", "extents", "surface", "width"):
        assert a[k] == b[k]
    assert a["lifted"] == pytest.approx(b["lifted"], abs=1e-6)


def test_sampled_objects_fit_the_hand_and_the_paper_range():
    cfg = settings.TrialConfig()
    rng = np.random.default_rng(0)
    for prim in ObjectPrimitive:
        for _ in range(5):
            spec = trial.sample_object(rng, prim, cfg)
            assert trial.narrowest_width(prim, spec.extents) <= cfg.opening - 2 * cfg.clearance
            assert spec.extents.min() >= 0.05 - 1e-9
    share = experiment.share_that_fits(2000)
    assert all(0 < v < 0.5 for v in share.values())


def test_tables_have_the_contract_columns():
    import pandas as pd

    trials = pd.DataFrame({"primitive": ["hexahedron", "hexahedron", "sphere"], "success": [True, False, True],
                           "failure": ["", "slip during the lift", ""]})
    t = experiment.fig11_table(trials)
    assert list(t.columns) == ["primitive", "trials", "successes", "rate", "ci_low", "ci_high", "paper_rate"]
    assert t.primitive.tolist() == ["hexahedron", "cylinder", "sphere"]
    assert t.successes.tolist() == [1, 0, 1] and t.trials.tolist() == [2, 0, 1]
    f = experiment.failure_table(trials)
    assert f.loc["slip during the lift", "hexahedron"] == 1 and f.to_numpy().sum() == 1


@pytest.mark.parametrize("kw, match", [({"perception": "camera"}, "perception"),
                                       ({"clearance": 0.2}, "clearance"), ({"lift": 0.0}, "lift")])
def test_impossible_trial_settings_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        settings.TrialConfig(**kw)


def test_spec_of_the_wrong_primitive_is_refused(world):
    with pytest.raises(ValueError, match="asks for a sphere"):
        trial.run_trial(0, "sphere", cfg=settings.TrialConfig(perception="ground_truth"), world=world,
                    spec=box_on_desk((0.08, 0.1, 0.1)))


def test_cli_grasp_true_shape(tmp_path, capsys):
    import json

    from repro.cli import main

    png = tmp_path / "trial.png"
    assert main(["grasp", "hexahedron", "--true-shape", "--seed", "1000", "--frames", str(png)]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["primitive"] == "hexahedron" and row["seed"] == 1000 and isinstance(row["success"], bool)
    assert png.stat().st_size > 1000
    assert main(["grasp", "sphere", "--true-shape", "--seed", "-3"]) == 2
    assert "repro grasp: error" in capsys.readouterr().err
    assert "additions" not in row                            # the paper's method unless asked
    assert main(["grasp", "hexahedron", "--true-shape", "--seed", "1000", "--ours"]) == 0
    assert json.loads(capsys.readouterr().out)["additions"] == ["box fallback", "lying cylinder from above",
                                                                  "grasps from the points", "sweep check"]


def test_failure_examples_pick_one_failed_trial_per_kind():
    import pandas as pd

    trials = pd.DataFrame({"primitive": ["cylinder", "cylinder", "sphere"], "seed": [1, 2, 3],
                           "success": [False, False, True], "failure": ["slip during the lift"] * 2 + [""],
                           "surface": ["side", "side", "cap"], "extents": ["0.1 0.1 0.2"] * 3})
    frames = {("cylinder", 1): [("a", None)], ("cylinder", 2): [("b", None)], ("sphere", 3): [("c", None)]}
    ex = experiment.failure_examples(trials, frames)
    assert len(ex) == 1 and ex[0][0].startswith("cylinder, seed 1: slip during the lift")
    assert experiment.failure_examples(trials, frames, ["wider than the opening"]) == []


def test_grasp_benchmark_sums_the_times_of_trials_already_run():
    import pandas as pd

    from repro.benchmarks import bench_grasping

    trials = pd.DataFrame({"wall_time": np.full(90, 0.5), "sim_time": np.full(90, 4.0)})
    b = bench_grasping(30, trials=trials).set_index("measure")
    assert b.loc["90 trials (s)", "value"] == 45.0 and b.loc["90 trials (s)", "target"] == "<= 600"
    assert b.loc["per trial (s, mean)", "value"] == 0.5
    assert "timed from: chapter 7's trials" in b.index


def test_trials_in_two_worker_processes_give_the_one_worker_table():
    cfg = settings.TrialConfig(perception="ground_truth")
    one, f1 = experiment.run_experiment(1, cfg=cfg, seed0=7, progress=False, workers=1, keep_frames=[("sphere", 7)],
                                       cache=False)
    two, f2 = experiment.run_experiment(1, cfg=cfg, seed0=7, progress=False, workers=2, keep_frames=[("sphere", 7)],
                                       cache=False)
    cols = [c for c in one.columns if c != "wall_time"]
    assert one[cols].astype(str).equals(two[cols].astype(str))
    assert set(f1) == set(f2) and ("sphere", 7) in f2 and len(f2[("sphere", 7)]) > 0
    with pytest.raises(ValueError, match="workers"):
        experiment.run_experiment(1, cfg=cfg, workers=0)


@pytest.mark.parametrize("name", ["YcbCrackerBox", "YcbTomatoSoupCan", "YcbMustardBottle"])
def test_mesh_collision_shape_sits_where_the_visual_mesh_is(world, name):
    from repro.everyday import load_mesh, resting_spec
    from repro.io import open3d

    mesh = load_mesh(name)
    lie = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ lie
    spec = resting_spec(mesh, R, (0.02, -0.01))
    body = world.place(sim_world.MeshObject(mesh, spec))
    v = mesh.vertices @ R.T + spec.T_world_object[:3, 3]
    # vertical rays over the object's footprint: the top of the convex decomposition
    # (pybullet) against the top of the visual mesh (Open3D); a wrong file frame would
    # put them centimetres apart
    lo, hi = v.min(0)[:2], v.max(0)[:2]
    xy = np.stack(np.meshgrid(*(np.linspace(a + 0.15 * (b - a), b - 0.15 * (b - a), 9) for a, b in zip(lo, hi))),
                  -1).reshape(-1, 2)
    top = np.c_[xy, np.full(len(xy), 0.5)]
    bullet = world.client.rayTestBatch(top.tolist(), np.c_[xy, np.full(len(xy), -0.1)].tolist())
    o3d = open3d()
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(mesh.triangles.astype(np.uint32)))
    rays = np.c_[top, np.tile([0.0, 0.0, -1.0], (len(xy), 1))].astype(np.float32)
    t_vis = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
    hit_vis, hit_bullet = np.isfinite(t_vis), np.array([h[0] == body for h in bullet])
    assert (hit_vis & hit_bullet).sum() >= 0.4 * len(xy) and (hit_vis != hit_bullet).mean() <= 0.1
    dz = np.abs((0.5 - t_vis) - np.array([h[3][2] for h in bullet]))[hit_vis & hit_bullet]
    assert np.median(dz) < 0.005 and np.percentile(dz, 90) < 0.015


@pytest.mark.parametrize("name", ["YcbFoamBrick", "YcbChipsCan"])
def test_a_resting_mesh_has_its_lowest_point_on_the_desk(world, name):
    # pybullet's bounding box of a mesh (a compound of convex hulls) reached 1-3 cm below
    # the desk under a resting object, which scored held objects as slipped
    from repro.everyday import load_mesh, resting_spec

    mesh = load_mesh(name)
    lie = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])     # on a side
    c, s = np.cos(0.7), np.sin(0.7)
    spec = resting_spec(mesh, np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ lie, (0.02, -0.01))
    world.place(sim_world.MeshObject(mesh, spec))
    world.step(240)
    assert abs(world.object_bottom()) < 0.004


def test_a_tilted_cylinder_has_its_lowest_point_from_its_geometry(world):
    a = np.deg2rad(30)                                  # axis 30 degrees from the vertical
    R = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, [0.0, 0.0, 0.5]
    spec = ObjectSpec(ObjectPrimitive.CYLINDER, np.array([0.08, 0.08, 0.2]), T)
    world.place(sim_world.PrimitiveObject(spec))        # in the air, not yet stepped
    assert world.object_bottom() == pytest.approx(0.5 - 0.04 * np.sin(a) - 0.1 * np.cos(a), abs=1e-6)


def test_mesh_trial_is_reproducible_and_never_wrong_for_the_bottle():
    import torch

    from repro.network import ShapeNets3D

    torch.manual_seed(0)
    net = ShapeNets3D().eval()                                 # untrained: any answer, but always the same
    with sim_world.World(settings.TrialConfig()) as w:
        a = trial.run_mesh_trial(2000, "YcbMustardBottle", net, world=w).row()
    b = trial.run_mesh_trial(2000, "YcbMustardBottle", net).row()   # a fresh world
    assert list(a)[:3] == ["mesh", "seed", "primitive"] and a["mesh"] == "YcbMustardBottle"
    assert a["primitive"] == "any" and a["failure"] != "wrong primitive"
    for k in ("success", "failure", "predicted", "extents", "surface"):
        assert a[k] == b[k]
    assert a["width"] == pytest.approx(b["width"], nan_ok=True)              # NaN when nothing was planned
    assert a["lifted"] == pytest.approx(b["lifted"], abs=1e-6)


def test_mesh_trials_refuse_true_shape_perception_and_unknown_meshes():
    from repro.everyday import MeshError

    with pytest.raises(ValueError, match="perception='network'"):
        trial.run_mesh_trial(0, "YcbCrackerBox", cfg=settings.TrialConfig(perception="ground_truth"))
    with pytest.raises(MeshError, match="unknown everyday object"):
        trial.run_mesh_trial(0, "YcbPineapple")


def test_mesh_grasp_table_counts_per_mesh_with_the_primitive_reference():
    import pandas as pd

    trials = pd.DataFrame({"mesh": ["YcbA", "YcbA", "YcbB", "YcbB", "YcbB"],
                           "primitive": ["cylinder", "cylinder", "any", "any", "any"],
                           "success": [True, False, True, True, False],
                           "failure": ["", "slip during the lift", "", "", "no object found"],
                           "predicted": ["cylinder", "hexahedron", "hexahedron", "sphere", ""]})
    ref = experiment.fig11_table(pd.DataFrame({"primitive": ["cylinder", "cylinder", "cylinder", "cylinder"],
                                      "success": [True, True, True, False]}))
    t = experiment.mesh_grasp_table(trials, reference=ref)
    assert t["mesh"].tolist() == ["YcbA", "YcbB"] and t.trials.tolist() == [2, 3]
    assert t.successes.tolist() == [1, 2] and t.rate.tolist() == [0.5, 2 / 3]
    assert t.predicted_hexahedron.tolist() == [1, 1] and t.predicted_nothing.tolist() == [0, 1]
    assert t.primitive_rate[0] == 0.75 and np.isnan(t.primitive_rate[1])
    f = experiment.failure_table(trials, by="mesh")
    assert list(f.columns) == ["YcbA", "YcbB"]
    assert f.loc["slip during the lift", "YcbA"] == 1 and f.loc["no object found", "YcbB"] == 1


def test_closing_sweep_check_grasps_a_low_box_higher_and_lifts_it():
    spec = box_on_desk((0.05, 0.07, 0.055))            # about the foam brick
    plain = settings.TrialConfig(perception="ground_truth")
    swept = settings.TrialConfig(perception="ground_truth", sweep_check=True)
    with sim_world.World(plain) as w:
        # the open hand clears the desk at the paper's grip depth; the closing fingers do not
        a = trial.run_trial(0, "hexahedron", cfg=plain, world=w, spec=spec)
        b = trial.run_trial(0, "hexahedron", cfg=swept, world=w, spec=spec)
    assert a.grasp is not None and b.grasp is not None
    assert b.success, b.failure
    assert not a.success and a.failure == "no finger contact"


def test_grasps_from_the_points_reach_a_grip_where_primitive_and_box_are_too_wide(tmp_path):
    import torch

    from repro.network import ShapeNets3D
    from repro.user_mesh import DEVELOPMENT_MESHES, development_mesh

    torch.manual_seed(0)
    net = ShapeNets3D().eval()                                 # untrained: any answer, but always the same
    mesh = development_mesh("handled block", tmp_path)
    assert (tmp_path / "handled_block.obj").is_file() and mesh.primitive is None
    assert np.sort(mesh.extents).round(3).tolist() == [0.06, 0.18, 0.24]
    three = dict(box_fallback=True, sweep_check=True, lying_from_above=True)
    with sim_world.World(settings.TrialConfig()) as w:       # lying flat: 18 x 24 cm seen from above
        a = trial.run_mesh_trial(0, mesh, net, settings.TrialConfig(**three), world=w, lying_share=0.0)
        b = trial.run_mesh_trial(0, mesh, net, settings.TrialConfig(**three, points_fallback=True), world=w,
                                 lying_share=0.0)
    assert a.failure == "wider than the opening" and a.grasp is None
    assert b.grasp is not None and b.grasp["surface"] == "slab" and b.failure != "wider than the opening"
    assert b.grasp["width"] < 0.06 and 0 < b.grasp["reach"] <= 0.03     # across the 4.5 cm grip, half its height
    assert settings.TrialConfig(points_fallback=True).additions() == ["grasps from the points"]
    assert set(DEVELOPMENT_MESHES) == {"handled block", "bent bar"}


def test_a_mesh_trial_does_not_depend_on_the_trials_its_world_ran_before():
    # with pybullet's default (contact pairs in the order bodies were made) this drill
    # trial lifted 17 cm in a fresh world and 11 cm after the two trials before it
    import torch

    from repro.network import ShapeNets3D

    torch.manual_seed(0)
    net = ShapeNets3D().eval()                                 # untrained: any answer, but always the same
    cfg = settings.TrialConfig(box_fallback=True, sweep_check=True, lying_from_above=True, points_fallback=True)
    fresh = trial.run_mesh_trial(2018, "YcbPowerDrill", net, cfg).row()
    with sim_world.World(cfg) as w:
        for seed in (2016, 2017):
            trial.run_mesh_trial(seed, "YcbPowerDrill", net, cfg, world=w)
        after = trial.run_mesh_trial(2018, "YcbPowerDrill", net, cfg, world=w).row()
    assert after["lifted"] == pytest.approx(fresh["lifted"], abs=1e-9)
    assert {k: after[k] for k in ("success", "failure", "surface")} == {k: fresh[k] for k in ("success", "failure", "surface")}
