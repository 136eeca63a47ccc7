"""Voxelization invariances and the 3D ShapeNets-style network."""

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from repro import network
from repro.data.segments import DataConfig, build_split, label_segments, train_seed_list
from repro.voxel import VoxelConfig, voxelize, voxelize_segments


def patch(kind, rng, n=1500):
    """Points of a surface patch about 1 m in front of the camera (camera frame)."""
    if kind == "rectangle":
        p = np.c_[rng.uniform(-0.08, 0.08, n), rng.uniform(-0.04, 0.04, n), np.zeros(n)]
    elif kind == "disk":
        r, a = 0.06 * np.sqrt(rng.random(n)), rng.uniform(0, 2 * np.pi, n)
        p = np.c_[r * np.cos(a), r * np.sin(a), np.zeros(n)]
    elif kind == "cylinder":
        a = rng.uniform(-1.2, 1.2, n)
        p = np.c_[0.06 * np.sin(a), rng.uniform(-0.1, 0.1, n), -0.06 * np.cos(a)]
    else:
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        u[:, 2] = -np.abs(u[:, 2])
        p = 0.07 * u
    return p + [0.1, -0.05, 1.0]


@pytest.mark.parametrize("kind", ["rectangle", "disk", "cylinder", "sphere"])
def test_voxelization_invariant_to_translation_and_scale(kind, rng):
    p = patch(kind, rng)
    view = p.mean(0)
    g = voxelize(p, view_dir=view)
    assert g.shape == (30, 30, 30) and g.dtype == np.uint8 and g.sum() > 50
    np.testing.assert_array_equal(voxelize(p + [0.3, -0.2, 0.5], view_dir=view), g)
    np.testing.assert_array_equal(voxelize(p * 2.5, view_dir=view), g)
    # the shape fills the 24^3 core and leaves the 3-voxel padding empty
    occ = np.argwhere(g)
    assert occ.min() >= 3 and occ.max() <= 26 and (occ.max(0) - occ.min(0)).max() >= 22


@pytest.mark.parametrize("kind", ["rectangle", "cylinder"])
def test_voxelization_nearly_invariant_to_rotation(kind, rng):
    p = patch(kind, rng)
    c = p.mean(0)
    R = Rotation.from_euler("xyz", [10, -15, 40], degrees=True).as_matrix()
    q = (p - c) @ R.T + c
    a, b = voxelize(p, view_dir=c), voxelize(q, view_dir=c)
    assert (a & b).sum() / (a | b).sum() > 0.8          # the canonical frame undoes the turn


def test_voxelize_bad_input():
    with pytest.raises(ValueError, match="at least 3"):
        voxelize(np.full((5, 3), np.nan))
    with pytest.raises(ValueError, match="core"):
        VoxelConfig(n=6, pad=3)


def test_network_output_shapes():
    net = network.ShapeNets3D()
    assert net(torch.zeros(3, 1, 30, 30, 30)).shape == (3, 4)
    table = network.architecture_table(net)
    assert table.parameters.iloc[-1] == sum(p.numel() for p in net.parameters())
    assert list(table["output shape"][1:4]) == ["48x13x13x13", "160x5x5x5", "512x2x2x2"]
    p = network.predict_proba(net, np.zeros((5, 30, 30, 30), np.uint8))
    assert p.shape == (5, 4) and np.allclose(p.sum(1), 1)


def test_tiny_training_set_is_learnt(rng):
    kinds = ["rectangle", "disk", "cylinder", "sphere"]
    grids = np.stack([voxelize(patch(k, rng)) for k in kinds for _ in range(3)])
    labels = np.repeat(np.arange(4), 3)
    cfg = network.TrainConfig(epochs=25, batch_size=4, lr=1e-3, dropout=0.0, augment_flips=False, bf16="off")
    net, history = network.train(grids, labels, cfg, progress=False)
    assert (network.predict_proba(net, grids, bf16="off").argmax(1) == labels).all()
    assert history[-1]["loss"] < history[0]["loss"]


def test_save_load_round_trip(tmp_path, rng):
    net = network.ShapeNets3D()
    x = np.stack([voxelize(patch("disk", rng)), voxelize(patch("sphere", rng))])
    f = network.save(net, tmp_path / "m.pt", meta={"note": "x"})
    back = network.load(f)
    np.testing.assert_array_equal(network.predict_proba(net, x, bf16="off"), network.predict_proba(back, x, bf16="off"))
    assert back.meta["note"] == "x"
    (tmp_path / "bad.pt").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="not a model"):
        network.load(tmp_path / "bad.pt")
    with pytest.raises(FileNotFoundError):
        network.load(tmp_path / "none.pt")


def test_training_is_deterministic(rng):
    grids = np.stack([voxelize(patch(k, rng)) for k in ["rectangle", "disk"] for _ in range(2)])
    labels = np.array([0, 0, 1, 1])
    cfg = network.TrainConfig(epochs=1, batch_size=2, bf16="off")
    a, _ = network.train(grids, labels, cfg, progress=False)
    b, _ = network.train(grids, labels, cfg, progress=False)
    for pa, pb in zip(a.parameters(), b.parameters()):
        assert torch.equal(pa, pb)


def test_warm_start_begins_from_the_given_weights_and_leaves_them(rng):
    kinds = ["rectangle", "disk", "cylinder", "sphere"]
    grids = np.stack([voxelize(patch(k, rng)) for k in kinds for _ in range(3)])
    labels = np.repeat(np.arange(4), 3)
    cfg = network.TrainConfig(epochs=25, batch_size=4, dropout=0.0, augment_flips=False, bf16="off")
    learnt, _ = network.train(grids, labels, cfg, progress=False)
    before = [p.detach().clone() for p in learnt.parameters()]
    one = network.TrainConfig(epochs=1, batch_size=4, lr=1e-6, dropout=0.0, augment_flips=False, bf16="off")
    warm, h_warm = network.train(grids, labels, one, progress=False, init=learnt)
    cold, h_cold = network.train(grids, labels, one, progress=False)
    assert all(torch.equal(a, b) for a, b in zip(before, learnt.parameters()))     # the start is not changed
    assert (network.predict_proba(warm, grids, bf16="off").argmax(1) == labels).all()
    assert h_warm[0]["loss"] < h_cold[0]["loss"]
    with pytest.raises(ValueError, match="warm start needs a network of grid 20"):
        network.train(grids[:, :20, :20, :20], labels, one, progress=False, init=learnt)


def test_segment_labels_and_dataset(tmp_path, monkeypatch):
    labels = np.array([0, 0, 0, 1, 1, -1, 2])
    sp = np.array([1, 1, 0, 3, 3, 0, -1])
    cls, purity = label_segments(labels, sp, np.array([0, 1, 2]))
    assert cls.tolist() == [1, 3, -1] and np.allclose(purity, [2 / 3, 1, 1])
    monkeypatch.setenv("REPRO_BUILD", str(tmp_path))
    cfg = DataConfig(n_train_scenes=2, n_val_scenes=0)
    g, y, table = build_split(train_seed_list(cfg), cfg, progress=False)
    assert len(g) == len(y) == len(table) > 10 and set(y) <= {0, 1, 2, 3}
    g2, y2, _ = build_split(train_seed_list(cfg), cfg, progress=False)      # from the cache
    np.testing.assert_array_equal(g, g2)
    ids, grids = voxelize_segments(np.zeros((4, 3)), np.full(4, -1))
    assert len(ids) == 0 and grids.shape == (0, 30, 30, 30)


@pytest.mark.parametrize("n", [16, 20, 40])
def test_shapenets_layers_fit_other_grid_sizes(n):
    import torch

    from repro.network import ShapeNets3D

    assert ShapeNets3D(n=n)(torch.zeros(2, 1, n, n, n)).shape == (2, 4)


def test_grid_too_small_for_the_layers_is_refused():
    from repro.network import ShapeNets3D

    with pytest.raises(ValueError, match="at least 16 voxels"):
        ShapeNets3D(n=12)


@pytest.mark.parametrize("n", [16, 30, 40])
def test_gemm_weight_gradients_match_pytorch_kernels(n):
    torch.manual_seed(0)
    net = network.ShapeNets3D(n=n, dropout=0.0).train()
    x = (torch.rand(3, 1, n, n, n) < 0.1).float()
    y = torch.tensor([0, 2, 3])

    def grads(gemm):
        net.gemm_weight_grad = gemm
        net.zero_grad()
        torch.nn.functional.cross_entropy(net(x), y).backward()
        return [p.grad.clone() for p in net.parameters()]

    def nodes(fn, seen):
        if fn is not None and fn not in seen:
            seen.add(fn)
            for nxt, _ in fn.next_functions:
                nodes(nxt, seen)
        return {type(f).__name__ for f in seen}

    net.gemm_weight_grad = True
    assert "_GemmWeightGradBackward" in nodes(net(x).grad_fn, set())      # the fast path is the one taken
    ours, theirs = grads(True), grads(False)
    for a, b in zip(ours, theirs):
        assert not torch.equal(a, torch.zeros_like(a))
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-6 * float(b.abs().max()))


def test_reused_likelihoods_compute_each_segmentation_once_and_give_a_fresh_calls_answer(monkeypatch):
    from repro import voxel

    net = network.ShapeNets3D(n=16).eval()
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(600, 3))
    lab = np.repeat(np.arange(3, dtype=np.int32), 200)
    fresh = network.segment_likelihoods(net, pts, lab, min_points=10)
    calls = []
    real = voxel.voxelize_segments
    monkeypatch.setattr(voxel, "voxelize_segments", lambda *a, **k: calls.append(1) or real(*a, **k))
    with network.reused_likelihoods():
        a = network.segment_likelihoods(net, pts, lab, min_points=10)
        b = network.segment_likelihoods(net, pts.copy(), lab.copy(), min_points=10)
        moved = pts.copy()
        moved[0, 0] += 1e-9                        # other points: computed again
        network.segment_likelihoods(net, moved, lab, min_points=10)
    assert len(calls) == 2
    for x in (a, b):
        assert np.array_equal(x[0], fresh[0]) and np.array_equal(x[1], fresh[1])
    network.segment_likelihoods(net, pts, lab, min_points=10)      # outside the context: nothing kept
    assert len(calls) == 3


def test_bf16_inference_copy_gives_autocasts_answer_and_follows_weight_changes(rng):
    """The bfloat16 copy of :func:`predict_proba` answers as autocast does, bit for bit, and is
    remade when the network's weights change in place (a training step, ``load_state_dict``)."""
    torch.manual_seed(0)
    net = network.ShapeNets3D(n=16).eval()
    grids = (rng.random((5, 16, 16, 16)) < 0.1).astype(np.uint8)

    def autocast_answer():
        with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16):
            logits = net(torch.from_numpy(grids).float().unsqueeze(1))
        return torch.softmax(logits.float(), dim=1).numpy().astype(np.float64)

    assert np.array_equal(network.predict_proba(net, grids, bf16="on"), autocast_answer())
    first = network._bf16_copy(net)
    assert network._bf16_copy(net) is first                       # same weights: the same copy
    other = network.ShapeNets3D(n=16)
    net.load_state_dict(other.state_dict())                       # in place: version counters move
    fresh = network.predict_proba(net, grids, bf16="on")
    assert network._bf16_copy(net) is not first
    assert np.array_equal(fresh, autocast_answer())
    with torch.no_grad():
        net.classifier[-1].bias.add_(1.0)
    assert np.array_equal(network.predict_proba(net, grids, bf16="on"), autocast_answer())
