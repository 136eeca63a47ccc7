"""The package's shape: seed ranges kept apart, an acyclic layered import graph, modules of a readable size."""

import ast

import pytest

from repro import paths
from repro.data import seeds
from repro.data.segments import DataConfig, train_seed_list, val_seed_list

LAYERS = [
    # 0: foundations (no pipeline stage)
    {"repro.paths", "repro.paper", "repro.primitives", "repro.progress", "repro.camera", "repro.raycast",
     "repro.voxel", "repro.cache", "repro.io", "repro.data.seeds", "repro.eval.rates", "repro.workers"},
    # 1: geometry and the pipeline's stages
    {"repro.fitting", "repro.fusion", "repro.grasp", "repro.segmentation", "repro.scene", "repro.network",
     "repro.sim.planning", "repro.sim.robot", "repro.object_split", "repro.contact"},
    # 2: data sets, scoring, baselines, the trained network, the composed pipeline
    {"repro.data.scans", "repro.data.segments", "repro.data.statistics", "repro.eval.matching",
     "repro.eval.segmentation", "repro.baselines.ransac", "repro.baselines.efficient_ransac",
     "repro.baselines.curvature", "repro.baselines.end_to_end", "repro.baselines.superquadric", "repro.training",
     "repro.everyday",
     "repro.pipeline", "repro.data.mosd", "repro.eval.objects", "repro.user_mesh", "repro.data.real"},
    # 3: experiments
    {"repro.approximation_experiment", "repro.sim.settings", "repro.sim.world", "repro.sim.trial",
     "repro.sim.experiment", "repro.benchmarks", "repro.real_experiment", "repro.real_training", "repro.data.rounded"},
    # 4: what people run and look at
    {"repro.plots", "repro.cli", "repro.reproduce", "repro.regress", "repro.status", "repro.prose", "repro.plots_split",
     "repro.plots_grasping", "repro.plots_real"},
]

LONG_MODULES = {
    "repro.segmentation": "one algorithm: support removal, object split and the paper's two-step surface "
                          "segmentation share their compiled kernels and configuration",
    "repro.scene": "one simulator: the scene sampler, the renderer and the exact ray-cast ground truth work on "
                   "the same specs and must stay bit-identical together",
}
"""Modules allowed over 500 lines, and why."""


def _modules() -> dict:
    root = paths.ROOT / "src"
    out = {}
    for f in (root / "repro").rglob("*.py"):
        parts = f.relative_to(root).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def _imports(mods: dict) -> dict:
    """Every import of a repro module by another, at module level or inside a function."""
    edges = {}
    for m, f in mods.items():
        pkg = m.split(".") if f.name == "__init__.py" else m.split(".")[:-1]
        out = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = ".".join(pkg[:len(pkg) - node.level + 1]) if node.level else ""
                target = ".".join(x for x in (base, node.module or "") if x)
                for a in node.names:
                    cand = f"{target}.{a.name}"
                    out.add(cand if cand in mods else target)
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names)
        edges[m] = {o for o in out if o in mods and o != m and not mods[o].name == "__init__.py"}
    return edges


def test_seed_ranges_of_one_generator_never_overlap():
    assert seeds.overlaps() == []
    purposes = {r.purpose for r in seeds.REGISTRY}
    assert purposes == {"train", "validation", "test", "benchmark"}


def test_training_and_test_seeds_come_from_their_ranges():
    data = DataConfig()
    assert all(s in seeds.TRAIN for s in train_seed_list(data))
    assert all(s in seeds.VALIDATION for s in val_seed_list(data))
    assert all(s in seeds.TEST for s in seeds.test_seeds(30))
    with pytest.raises(ValueError, match="must stay in"):
        DataConfig(n_train_scenes=seeds.TRAIN.stop + 1)


def test_benchmarks_time_scenes_of_their_own():
    import inspect

    from repro import benchmarks

    for fn, rng in ((benchmarks.bench_scans, seeds.BENCH_SCANS), (benchmarks.bench_segmentation, seeds.BENCH_SEGMENTATION),
                    (benchmarks.bench_approximate, seeds.BENCH_APPROXIMATE)):
        assert inspect.signature(fn).parameters["seed0"].default in rng


def test_every_module_has_a_layer():
    assert set(_modules()) - {"repro", "repro.data", "repro.eval", "repro.sim", "repro.baselines"} \
        == set().union(*LAYERS)


def test_imports_never_go_up_a_layer_and_have_no_cycle():
    mods = _modules()
    layer = {m: i for i, names in enumerate(LAYERS) for m in names}
    edges = _imports(mods)
    upward = [(m, o) for m, out in edges.items() for o in out if m in layer and layer[o] > layer[m]]
    assert upward == []
    state = {}

    def visit(m, stack):
        state[m] = "open"
        for o in edges.get(m, ()):
            if state.get(o) == "open":
                raise AssertionError("import cycle: " + " -> ".join(stack + [o]))
            if o not in state:
                visit(o, stack + [o])
        state[m] = "done"

    for m in edges:
        if m not in state:
            visit(m, [m])


def test_modules_stay_readable():
    long = {m: len(f.read_text().splitlines()) for m, f in _modules().items()
            if len(f.read_text().splitlines()) > 500}
    assert set(long) <= set(LONG_MODULES), long


def test_open3d_path_finds_the_objects_and_the_comparison_names_each_frame():
    from repro import benchmarks
    from repro.scene import SceneConfig, simulate

    scan = simulate(seeds.BENCH_SEGMENTATION.start, SceneConfig(n_objects=3))
    labels = benchmarks.open3d_path(scan.points)
    assert len(set(labels[labels >= 0].tolist())) >= 3        # DBSCAN separates the three objects
    t = benchmarks.bench_against_open3d({"sim": scan}, repeats=1)
    assert t.measure.tolist() == ["sim: ours (ms, median)", "sim: ours, convexity split (ms, median)",
                                  "sim: Open3D's path (ms, median)", "Open3D's path ÷ ours (median over the frames)"]
    assert t.value.iloc[-1] == pytest.approx(t.value.iloc[2] / t.value.iloc[0], rel=0.05)


def test_real_frame_benchmark_times_each_frame_with_the_setting_for_recordings(monkeypatch):
    """``bench_approximate_real`` runs the warm pipeline with what ``repro approximate`` runs on recordings."""
    import torch

    from repro import benchmarks, pipeline, real_training
    from repro.network import ShapeNets3D
    from repro.scene import SceneConfig, simulate

    seen = []
    real_call = pipeline.Pipeline.__call__
    monkeypatch.setattr(pipeline.Pipeline, "__call__", lambda self, scan: seen.append(self.cfg) or real_call(self, scan))
    torch.manual_seed(0)
    scan = simulate(seeds.BENCH_SEGMENTATION.start, SceneConfig(n_objects=2))
    t = benchmarks.bench_approximate_real({"a": scan, "b": scan}, repeats=2, net=ShapeNets3D())
    assert t.measure.tolist()[-2:] == ["a: per frame (ms, median)", "b: per frame (ms, median)"]
    assert {m.split(" (")[0] for m in t.measure[:-2]} == {"segmentation", "network", "fitting", "grasps"}
    assert (t.value > 0).all() and len(seen) == 1 + 2 * 3      # the warm-up, then per frame one untimed and two timed
    assert all(c.segmentation.boundary_angle == real_training.REAL_SCAN_ANGLE
               and c.segmentation.object_split == "convexity+stacks" for c in seen)
    st = benchmarks.stage_times(t)                         # the stage means beside their budgets
    budgets = benchmarks.STAGE_BUDGETS_MS["real"]
    assert st.frames.unique().tolist() == ["real"] and st.stage.tolist() == list(budgets)
    assert st.budget_ms.tolist() == list(budgets.values())
    assert st.ms.tolist() == [float(t.value[t.measure == f"{k} (ms, mean)"].iloc[0]) for k in budgets]
    assert sum(budgets.values()) == benchmarks.FRAME_BUDGET_MS == sum(benchmarks.STAGE_BUDGETS_MS["simulated"].values())
    assert t.target[t.measure == "segmentation (ms, mean)"].iloc[0] == f"<= {budgets['segmentation']}"
