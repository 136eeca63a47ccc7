"""The artifact cache: keys from configurations and versions (never source text), atomic, self-healing."""

import ast
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import warnings

import pytest

from repro import cache, network, paths
from repro.baselines import end_to_end
from repro.data.scans import scans_key
from repro.data.segments import DataConfig, split_key, val_seed_list
from repro.training import model_file, network_key, train_or_load

CHAIN = """
import json
import repro
from repro import training
from repro.baselines import end_to_end
from repro.data import scans, segments
print(json.dumps({"file": repro.__file__, "scans": str(scans.scans_key()),
                  "segments": str(segments.split_key(segments.val_seed_list(segments.DataConfig()), segments.DataConfig())),
                  "surface": str(training.network_key()), "end_to_end": str(end_to_end.network_key())}))
"""


def chain_keys(pythonpath=None) -> dict:
    """The book's default chain of keys, computed in a fresh interpreter."""
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = str(pythonpath)
    out = subprocess.run([sys.executable, "-c", CHAIN], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout)


def test_same_configuration_same_key_in_two_processes():
    a, b = chain_keys(), chain_keys()
    assert a == b
    assert a["surface"] == str(network_key())          # and in this one


def test_key_changes_with_config_version_parent_and_library(monkeypatch):
    k = cache.key("scans", {"n_objects": 10})
    assert cache.key("scans", {"n_objects": 11}).digest != k.digest
    child = cache.key("segments", {"seeds": [0]}, [k])
    assert cache.key("segments", {"seeds": [0]}, [cache.key("scans", {"n_objects": 11})]).digest != child.digest
    monkeypatch.setattr(cache, "library_versions", lambda names: {n: "0.0" for n in names})
    assert cache.key("scans", {"n_objects": 10}).digest != k.digest
    with pytest.raises(ValueError, match="not made from"):
        cache.key("scans", {}, [child])


@pytest.mark.parametrize("stage", ["scans", "segments", "objects"])
def test_bumping_a_version_changes_every_child_key(monkeypatch, stage):
    data = DataConfig()
    before = {"segments": split_key(val_seed_list(data), data), "surface": network_key(data),
              "end_to_end": end_to_end.network_key(data), "scans": scans_key(data.scene)}
    monkeypatch.setitem(cache.STAGES, stage, dataclasses.replace(cache.STAGES[stage],
                                                                 version=cache.STAGES[stage].version + 1))
    after = {"segments": split_key(val_seed_list(data), data), "surface": network_key(data),
             "end_to_end": end_to_end.network_key(data), "scans": scans_key(data.scene)}
    downstream = {"scans": {"scans", "segments", "surface", "end_to_end"},
                  "segments": {"segments", "surface"}, "objects": {"end_to_end"}}[stage]
    for name in before:
        assert (before[name].digest != after[name].digest) == (name in downstream), name


def test_resolved_training_settings_are_in_the_key():
    d = network.resolved_config(network.TrainConfig())
    assert d["bf16"] in ("on", "off") and d["threads"] == 2
    assert network_key().payload["config"]["train"]["bf16"] in ("on", "off")


def test_every_stage_names_known_parents_and_libraries():
    import importlib.util

    for st in cache.STAGES.values():
        assert set(st.parents) <= set(cache.STAGES)
        assert all(v != "absent" for v in cache.library_versions(st.libraries).values())
        assert all(importlib.util.find_spec(m) for m in st.made_by)


def test_docstring_only_edits_invalidate_nothing(tmp_path):
    """Rewrite every docstring of the package; the default chain keeps its keys (no retraining)."""
    src = tmp_path / "src"
    shutil.copytree(paths.ROOT / "src" / "repro", src / "repro")
    edited = 0
    for f in (src / "repro").rglob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) \
                    and ast.get_docstring(node, clean=False) is not None:
                node.body[0].value.value += "\n\nEdited: a docstring-only change."
                edited += 1
        f.write_text(ast.unparse(tree))
    assert edited > 100
    original, changed = chain_keys(), chain_keys(src)
    assert changed.pop("file").startswith(str(src)) and original.pop("file").startswith(str(paths.ROOT))
    assert changed == original


def test_unreadable_entry_is_rebuilt_with_a_warning(tmp_path, monkeypatch):
    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    k = cache.key("scans", {"test": 1})
    calls = []

    def make():
        calls.append(1)
        return {"x": __import__("numpy").arange(3)}

    a = cache.load_or_make(k, make, cache.save_arrays, cache.load_arrays)
    b = cache.load_or_make(k, make, cache.save_arrays, cache.load_arrays)
    assert len(calls) == 1 and (a["x"] == b["x"]).all()
    f = cache.path(k)
    assert json.loads(f.with_name(f.name + ".json").read_text())["stage"] == "scans"
    f.write_bytes(f.read_bytes()[:20])                   # truncated
    with pytest.warns(cache.CacheWarning, match="unreadable"):
        c = cache.load_or_make(k, make, cache.save_arrays, cache.load_arrays)
    assert len(calls) == 2 and (c["x"] == a["x"]).all()
    assert [p.name for p in f.parent.iterdir() if p.name.startswith(".")] == []   # no temporary left


def test_failed_write_leaves_no_file(tmp_path):
    target = tmp_path / "x.npz"

    def fail(tmp):
        with open(tmp, "w") as fh:
            fh.write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        cache.write_atomic(target, fail)
    assert list(tmp_path.iterdir()) == []


def test_corrupt_model_file_is_retrained(tmp_path, monkeypatch):
    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    data, train_cfg = DataConfig(n_train_scenes=2, n_val_scenes=1), network.TrainConfig(epochs=1)
    net, history, _ = train_or_load(data, train_cfg, progress=False)
    f = model_file(data, train_cfg)
    assert f.is_file() and len(history) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # a readable model loads without a word
        train_or_load(data, train_cfg, progress=False)
    f.write_bytes(b"not a model")
    with pytest.warns(cache.CacheWarning, match="unreadable"):
        again, _, _ = train_or_load(data, train_cfg, progress=False)
    assert network.load(f).n_classes == again.n_classes == 4


def test_grasp_trials_are_keyed_by_their_network_and_settings(monkeypatch):
    from repro.sim.experiment import trials_key
    from repro.sim.settings import TrialConfig

    class Net:
        meta = {"cache_key": ["surface-network", "0123456789abcdef"]}

    a = trials_key(30, Net(), TrialConfig(), 1000, [("cylinder", 1000)], ("hexahedron",))
    assert a.payload["parents"] == [{"stage": "surface-network", "key": "0123456789abcdef"}]
    Net.meta = {"cache_key": ["surface-network", "fedcba9876543210"]}
    assert trials_key(30, Net(), TrialConfig(), 1000, [("cylinder", 1000)], ("hexahedron",)).digest != a.digest
    assert trials_key(30, Net(), TrialConfig(lift=0.2), 1000, [("cylinder", 1000)], ("hexahedron",)).digest \
        != trials_key(30, Net(), TrialConfig(), 1000, [("cylinder", 1000)], ("hexahedron",)).digest
    Net.meta = {}                                        # a network the cache did not make: no caching
    assert trials_key(30, Net(), TrialConfig(), 1000, (), ("hexahedron",)) is None
    assert trials_key(30, None, TrialConfig(perception="ground_truth"), 1000, (), ("hexahedron",)) is not None


def test_trained_network_carries_its_key(tmp_path, monkeypatch):
    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    data, train_cfg = DataConfig(n_train_scenes=2, n_val_scenes=1), network.TrainConfig(epochs=1)
    net, _, _ = train_or_load(data, train_cfg, progress=False)
    assert net.meta["cache_key"] == ["surface-network", network_key(data, train_cfg).digest]
    again, _, _ = train_or_load(data, train_cfg, progress=False)          # from the cache: the same key
    assert again.meta["cache_key"] == net.meta["cache_key"]
