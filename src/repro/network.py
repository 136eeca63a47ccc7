"""The 3D-DNN: a 3D ShapeNets-style voxel CNN that scores four surface primitives.

Layers follow 3D ShapeNets (Wu et al. 2015), as the paper uses it (Sec. 3.3): three 3D
convolutions (48 filters 6^3 stride 2, 160 filters 5^3 stride 2, 512 filters 4^3 stride 1)
and two fully connected layers (1200, then one unit per class). Wu et al. pre-trained
theirs as a convolutional deep belief network and fine-tuned it; we train the same
layers discriminatively from scratch with cross-entropy, ReLU activations and dropout
(modern practice; the book says so).
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import time
import weakref
from pathlib import Path

import numpy as np
import torch
from torch import nn

from .cache import ReuseScope
from .primitives import SurfacePrimitive


class ShapeNets3D(nn.Module):
    """3D ShapeNets layers: input ``B x 1 x n x n x n`` occupancy, output ``B x n_classes`` logits.

    Examples
    --------
    >>> net = ShapeNets3D()
    >>> net(torch.zeros(2, 1, 30, 30, 30)).shape
    torch.Size([2, 4])
    """

    def __init__(self, n_classes: int = 4, n: int = 30, dropout: float = 0.5) -> None:
        super().__init__()
        self.n, self.n_classes = n, n_classes
        self.gemm_weight_grad = True
        s2 = ((n - 6) // 2 + 1 - 5) // 2 + 1          # side after the second convolution
        if s2 < 1:
            raise ValueError(f"the 3D ShapeNets layers need a grid of at least 16 voxels a side, got {n}")
        # the third layer's 4^3 kernel needs 4 voxels; smaller grids (N < 26) get a kernel that fits
        self.features = nn.Sequential(
            nn.Conv3d(1, 48, kernel_size=6, stride=2), nn.ReLU(inplace=True),
            nn.Conv3d(48, 160, kernel_size=5, stride=2), nn.ReLU(inplace=True),
            nn.Conv3d(160, 512, kernel_size=min(4, s2), stride=1), nn.ReLU(inplace=True),
        )
        with torch.no_grad():
            flat = self.features(torch.zeros(1, 1, n, n, n)).numel()
        self.classifier = nn.Sequential(
            nn.Flatten(), nn.Dropout(dropout), nn.Linear(flat, 1200), nn.ReLU(inplace=True),
            nn.Dropout(dropout), nn.Linear(1200, n_classes),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits of a batch of voxel grids.

        While training in float32 the first and the third convolution take their weight
        gradients from one matrix product over the unfolded input (:class:`_GemmWeightGrad`):
        the same numbers up to rounding, and faster on CPUs without bfloat16
        (``gemm_weight_grad = False``: PyTorch's own kernels throughout).
        """
        if not (self.gemm_weight_grad and self.training and torch.is_grad_enabled()) \
                or torch.is_autocast_enabled("cpu"):
            return self.classifier(self.features(x))
        f = self.features
        x = f[1](_GemmWeightGrad.apply(x, f[0].weight, f[0].bias, f[0].stride[0]))
        x = f[3](f[2](x))
        x = f[5](_GemmWeightGrad.apply(x, f[4].weight, f[4].bias, f[4].stride[0]))
        return self.classifier(x)


def _patches(x: torch.Tensor, k: int, s: int) -> torch.Tensor:
    """The ``k^3`` patches at stride ``s`` of ``x`` (B, C, D, H, W), one row each: ``(B * out voxels, C * k^3)``."""
    p = x.unfold(2, k, s).unfold(3, k, s).unfold(4, k, s)        # B, C, oD, oH, oW, k, k, k
    return p.permute(0, 2, 3, 4, 1, 5, 6, 7).reshape(-1, x.shape[1] * k ** 3)


class _GemmWeightGrad(torch.autograd.Function):
    """A 3D convolution whose weight gradient is one matrix product of the output gradient and
    the input's patches; the input gradient is the transposed convolution, as PyTorch's own.

    PyTorch's float32 CPU kernel computes the weight gradient of a convolution with one
    input channel (layer 1) or a 2^3 output (layer 3) far below the speed of a matrix
    product; :func:`repro.benchmarks.bench_network` times training both ways.
    """

    @staticmethod
    def forward(ctx, x, weight, bias, stride):
        ctx.save_for_backward(x, weight)
        ctx.stride = stride
        return nn.functional.conv3d(x, weight, bias, stride=stride)

    @staticmethod
    def backward(ctx, grad):
        x, weight = ctx.saved_tensors
        s, k = ctx.stride, weight.shape[-1]
        g = grad.transpose(0, 1).reshape(grad.shape[1], -1)          # out channels x (B * out voxels)
        grad_w = (g @ _patches(x, k, s)).reshape(weight.shape)
        grad_x = None
        if ctx.needs_input_grad[0]:
            grad_x = nn.functional.conv_transpose3d(grad, weight, stride=s)
            pad = [a - b for a, b in zip(x.shape[2:], grad_x.shape[2:])]
            if any(pad):
                grad_x = nn.functional.pad(grad_x, (0, pad[2], 0, pad[1], 0, pad[0]))
        return grad_x, grad_w, grad.sum((0, 2, 3, 4)), None


def architecture_table(net: ShapeNets3D):
    """Layer, output shape and parameter count of every layer with weights (a pandas DataFrame)."""
    import pandas as pd

    rows = []
    x = torch.zeros(1, 1, net.n, net.n, net.n)
    rows.append({"layer": "input (occupancy)", "output shape": "x".join(map(str, x.shape[1:])), "parameters": 0})
    for module in list(net.features) + list(net.classifier):
        x = module(x)
        if isinstance(module, (nn.Conv3d, nn.Linear)):
            if isinstance(module, nn.Conv3d):
                name = f"conv {module.out_channels} filters {module.kernel_size[0]}^3 stride {module.stride[0]}"
            else:
                name = f"fully connected {module.out_features}"
            rows.append({"layer": name, "output shape": "x".join(map(str, x.shape[1:])),
                         "parameters": sum(p.numel() for p in module.parameters())})
    df = pd.DataFrame(rows)
    return pd.concat([df, pd.DataFrame([{"layer": "total", "output shape": "",
                                         "parameters": int(df.parameters.sum())}])], ignore_index=True)


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Training settings (our choices; the paper gives none)."""

    epochs: int = 5
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-4
    dropout: float = 0.5
    balance_classes: bool = True
    augment_flips: bool = True
    bf16: str = "auto"          # "auto": bfloat16 autocast where the CPU has native support
    gemm_weight_grad: bool = True   # float32: layers 1 and 3 take weight gradients from one matrix product
    seed: int = 0
    threads: int = 2

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or not self.lr > 0:
            raise ValueError("epochs and batch_size must be >= 1 and lr > 0")
        if self.bf16 not in ("auto", "on", "off"):
            raise ValueError(f"bf16 must be 'auto', 'on' or 'off', got {self.bf16!r}")


def use_bf16(setting: str = "auto") -> bool:
    """Whether to autocast to bfloat16 (native AVX-512 BF16 or AMX on this CPU, unless forced)."""
    if setting != "auto":
        return setting == "on"
    cpu = torch.cpu
    return bool(getattr(cpu, "_is_avx512_bf16_supported", lambda: False)()
                or getattr(cpu, "_is_amx_tile_supported", lambda: False)())


def resolved_config(cfg: TrainConfig) -> dict:
    """``cfg`` as a dict with ``bf16`` resolved for this CPU (``"on"`` or ``"off"``): the cache key's form."""
    d = dataclasses.asdict(cfg)
    d["bf16"] = "on" if use_bf16(cfg.bf16) else "off"
    if d["bf16"] == "on":
        d["gemm_weight_grad"] = False     # bfloat16 autocast always takes PyTorch's kernels
    return d


def _batches(n: int, size: int, rng: np.random.Generator | None):
    order = rng.permutation(n) if rng is not None else np.arange(n)
    for i in range(0, n, size):
        yield order[i:i + size]


def train(grids: np.ndarray, labels: np.ndarray, cfg: TrainConfig = TrainConfig(), val=None,
          progress: bool = True, n_classes: int = 4, init: "ShapeNets3D | None" = None):
    """Train a :class:`ShapeNets3D` on voxel grids.

    Parameters
    ----------
    grids : (S, n, n, n) uint8 occupancy.
    labels : (S,) int class (0..n_classes-1; by default :class:`~repro.primitives.SurfacePrimitive`).
    val : optional ``(grids, labels)`` scored after every epoch.
    init : optional trained network whose weights the training starts from (a warm start:
        it is not changed); its grid size and classes must match. None: random weights.

    Returns
    -------
    net : ShapeNets3D (in eval mode)
    history : list of dict, one per epoch (loss, accuracy, val_loss, val_accuracy, seconds)
    """
    from .progress import bar as progress_bar

    grids = np.asarray(grids)
    labels = np.asarray(labels, np.int64)
    if len(grids) == 0 or len(grids) != len(labels):
        raise ValueError(f"need as many labels as grids (and at least one), got {len(grids)} and {len(labels)}")
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    net = ShapeNets3D(n_classes=n_classes, n=grids.shape[1], dropout=cfg.dropout)
    if init is not None:
        if (init.n, init.n_classes) != (net.n, net.n_classes):
            raise ValueError(f"a warm start needs a network of grid {net.n} and {net.n_classes} classes, "
                             f"got grid {init.n} and {init.n_classes} classes")
        net.load_state_dict(init.state_dict())
    net.gemm_weight_grad = cfg.gemm_weight_grad
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps = cfg.epochs * math.ceil(len(grids) / cfg.batch_size)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=steps)
    counts = np.bincount(labels, minlength=n_classes).astype(float)
    weight = torch.tensor(np.where(counts > 0, counts.sum() / (n_classes * np.maximum(counts, 1)), 0.0),
                          dtype=torch.float32) \
        if cfg.balance_classes else None
    bf16 = use_bf16(cfg.bf16)
    history = []
    bar = progress_bar(desc="training", total=steps, enabled=progress, mininterval=20.0)
    for epoch in range(cfg.epochs):
        net.train()
        t0 = time.perf_counter()
        tot, correct, loss_sum = 0, 0, 0.0
        for idx in _batches(len(grids), cfg.batch_size, rng):
            x = torch.from_numpy(grids[idx]).float().unsqueeze(1)
            if cfg.augment_flips:      # the canonical frame fixes axes up to these mirror images
                flip = rng.random(2) < 0.5
                dims = [d for d, f in zip((2, 3), flip) if f]
                if dims:
                    x = torch.flip(x, dims)
            y = torch.from_numpy(labels[idx])
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                logits = net(x)
            loss = nn.functional.cross_entropy(logits.float(), y, weight=weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            loss_sum += loss.item() * len(idx)
            correct += int((logits.argmax(1) == y).sum())
            tot += len(idx)
            bar.update(1)
        row = {"epoch": epoch + 1, "loss": loss_sum / tot, "accuracy": correct / tot,
               "seconds": time.perf_counter() - t0}
        if val is not None and len(val[0]):
            p = predict_proba(net, val[0], bf16=cfg.bf16)
            yv = np.asarray(val[1])
            row["val_loss"] = float(-np.mean(np.log(np.clip(p[np.arange(len(yv)), yv], 1e-9, 1))))
            row["val_accuracy"] = float((p.argmax(1) == yv).mean())
        history.append(row)
    bar.close()
    net.eval()
    return net, history


@torch.no_grad()
def predict_proba(net: ShapeNets3D, grids: np.ndarray, batch_size: int = 256, bf16: str = "auto") -> np.ndarray:
    """Softmax likelihoods ``(S, 4)`` of the four surface primitives for each voxel grid."""
    net.eval()
    grids = np.asarray(grids)
    if len(grids) == 0:
        return np.zeros((0, net.n_classes))
    out = []
    use = use_bf16(bf16)
    model, dtype = (_bf16_copy(net), torch.bfloat16) if use else (net, torch.float32)
    for i in range(0, len(grids), batch_size):
        logits = model(torch.from_numpy(grids[i:i + batch_size]).to(dtype).unsqueeze(1))
        out.append(torch.softmax(logits.float(), dim=1).numpy())
    return np.concatenate(out).astype(np.float64)


_BF16_COPIES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Network -> (state of its weights, its bfloat16 copy): :func:`_bf16_copy`'s."""


def _bf16_copy(net: ShapeNets3D) -> ShapeNets3D:
    """``net`` with its weights in bfloat16 (eval mode), made once per state of its weights.

    Autocast gives the same logits bit for bit but casts every weight on every call
    (about 3 ms of a 20-segment batch here). The copy is remade when any parameter or
    buffer of ``net`` was changed in place since (a training step, ``load_state_dict``),
    which PyTorch's version counters tell.
    """
    state = tuple((t.data_ptr(), t._version) for t in [*net.parameters(), *net.buffers()])
    hit = _BF16_COPIES.get(net)
    if hit is None or hit[0] != state:
        twin = copy.deepcopy(net).to(torch.bfloat16).eval()
        for p in twin.parameters():
            p.requires_grad_(False)
        hit = _BF16_COPIES[net] = (state, twin)
    return hit[1]


def save(net: ShapeNets3D, path, meta: dict | None = None) -> Path:
    """Save weights (and ``meta``) atomically to ``path`` (a ``.pt`` file)."""
    from .cache import write_atomic

    payload = {"state_dict": net.state_dict(), "n": net.n, "n_classes": net.n_classes, "meta": meta or {}}
    return write_atomic(Path(path), lambda tmp: torch.save(payload, tmp))


def load(path) -> ShapeNets3D:
    """Load a network written by :func:`save` (in eval mode)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
        net = ShapeNets3D(n_classes=payload["n_classes"], n=payload["n"])
        net.load_state_dict(payload["state_dict"])
    except Exception as e:
        raise ValueError(f"{path}: not a model saved by repro.network.save ({type(e).__name__}: {e})") from e
    net.meta = payload.get("meta", {})
    net.eval()
    return net


def segment_likelihoods(net: ShapeNets3D, points: np.ndarray, segment_label: np.ndarray, vox_cfg=None,
                        min_points: int = 30, bf16: str = "auto"):
    """Surface-primitive likelihoods of every segment of a scan with at least ``min_points`` points.

    Returns
    -------
    ids : (S,) segment labels.
    proba : (S, 4) softmax likelihoods, columns in :class:`~repro.primitives.SurfacePrimitive` order.
    """
    from .voxel import VoxelConfig, voxelize_segments

    vox_cfg = vox_cfg or VoxelConfig(n=net.n)
    table = _REUSED.table
    if table is None:
        ids, grids = voxelize_segments(points, segment_label, vox_cfg, min_points)
        return ids, predict_proba(net, grids, bf16=bf16)
    k = (id(net), repr(vox_cfg), int(min_points), bf16, _digest(points), _digest(segment_label))
    hit = table.get(k)
    if hit is None:     # the entry holds the network, so no other object can take its id meanwhile
        ids, grids = voxelize_segments(points, segment_label, vox_cfg, min_points)
        hit = table[k] = (net, ids, predict_proba(net, grids, bf16=bf16))
    return hit[1].copy(), hit[2].copy()


def _digest(a) -> tuple:
    """An array's dtype, shape and a 128-bit BLAKE2 digest of its bytes: what :func:`reused_likelihoods` knows it by."""
    import hashlib

    a = np.ascontiguousarray(a)
    return a.dtype.str, a.shape, hashlib.blake2b(a.data, digest_size=16).digest()


_REUSED = ReuseScope()


@contextlib.contextmanager
def reused_likelihoods():
    """Within this context :func:`segment_likelihoods` computes each (network, scan, segmentation,
    settings) once and hands back copies of the same answer on every later call.

    For experiments that score one network on the same segments several times (chapter 9
    asks for the surface primitives and, through :func:`repro.pipeline.approximate`, the
    object primitives of each segmentation). A call is known by its network object (held
    on to until the context ends), its settings and digests of the points and segment
    labels, so the answers are the ones a fresh call gives.

    >>> net = ShapeNets3D(n=16).eval()
    >>> pts = np.random.default_rng(0).normal(size=(200, 3))
    >>> lab = np.zeros(200, np.int32)
    >>> with reused_likelihoods():
    ...     a, b = segment_likelihoods(net, pts, lab), segment_likelihoods(net, pts, lab)
    >>> bool((a[0] == b[0]).all() and (a[1] == b[1]).all())
    True
    """
    with _REUSED.active():
        yield


CLASS_NAMES = [s.label for s in SurfacePrimitive]
"""Class index -> surface-primitive name."""
