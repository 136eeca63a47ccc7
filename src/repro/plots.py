"""Figures the notebooks draw (matplotlib; one function per figure kind)."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from .camera import axial_sigma
from .primitives import ObjectPrimitive, SurfacePrimitive

SURFACE_COLORS = {SurfacePrimitive.RECTANGLE: "#d62728", SurfacePrimitive.DISK: "#2ca02c",
                  SurfacePrimitive.CYLINDRICAL_SURFACE: "#ff7f0e", SurfacePrimitive.SPHERICAL_CAP: "#1f77b4"}
"""Colour of each surface primitive in every figure of the book."""
OBJECT_COLORS = {ObjectPrimitive.HEXAHEDRON: "red", ObjectPrimitive.CYLINDER: "green",
                 ObjectPrimitive.SPHERE: "blue"}
"""The paper's Figure 9 colours: hexahedron red, cylinder green, sphere blue."""


def _surface_cmap():
    return ListedColormap(["#dddddd"] + [SURFACE_COLORS[s] for s in SurfacePrimitive])


def _legend(ax, colors: dict, **kw):
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=c, label=k.label) for k, c in colors.items()], **kw)


def scan_overview(scan, figsize=(15, 4.2)):
    """Colour image, depth image and surface-primitive ground truth of one scan, side by side."""
    fig, axes = plt.subplots(1, 3, figsize=figsize, constrained_layout=True)
    if scan.rgb is not None:
        axes[0].imshow(scan.rgb)
    axes[0].set_title("colour (pybullet TinyRenderer)")
    im = axes[1].imshow(scan.points[..., 2], cmap="viridis")
    fig.colorbar(im, ax=axes[1], label="depth z [m]", shrink=0.8)
    axes[1].set_title("depth (white: no return)")
    sp = scan.labels.get("surface_primitive")
    if sp is not None:
        axes[2].imshow(sp.astype(int) + 1, cmap=_surface_cmap(), vmin=0, vmax=4, interpolation="nearest")
        _legend(axes[2], SURFACE_COLORS, loc="lower right", fontsize=8)
    axes[2].set_title("ground truth: surface primitive")
    for a in axes:
        a.set_xticks([])
        a.set_yticks([])
    return fig


def point_cloud(scan, stride: int = 3, figsize=(8, 6), elev: float = 35, azim: float = -60):
    """The scan's points in the world frame, coloured by surface primitive (desk grey)."""
    pts = scan.points[::stride, ::stride].reshape(-1, 3).astype(np.float64)
    sp = scan.labels["surface_primitive"][::stride, ::stride].ravel()
    ok = np.all(np.isfinite(pts), axis=1)
    pts, sp = pts[ok], sp[ok]
    T = scan.T_world_camera
    pw = pts @ T[:3, :3].T + T[:3, 3]
    fig = plt.figure(figsize=figsize)
    ax = fig.add_subplot(projection="3d")
    desk = sp < 0
    ax.scatter(*pw[desk].T, s=0.3, c="#bbbbbb", alpha=0.3)
    for s, c in SURFACE_COLORS.items():
        m = sp == s
        ax.scatter(*pw[m].T, s=1.0, c=c, label=s.label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    obj = pw[~desk]
    if len(obj):
        lo, hi = obj.min(0) - 0.05, obj.max(0) + 0.05
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(-0.02, max(hi[2], 0.3))
        ax.set_box_aspect((hi[0] - lo[0], hi[1] - lo[1], max(hi[2], 0.3) + 0.02))
    ax.view_init(elev=elev, azim=azim)
    ax.legend(loc="upper left", markerscale=6, fontsize=8)
    ax.set_title("point cloud (world frame), coloured by surface primitive")
    return fig


def noise_model(z=np.linspace(0.5, 4.5, 100), thetas_deg=(0, 30, 50, 65, 75), figsize=(6, 4)):
    """Axial noise of the Kinect V2 model against depth, one curve per incidence angle."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    for t in thetas_deg:
        ax.plot(z, 1e3 * axial_sigma(z, math.radians(t)), label=f"θ = {t}°")
    ax.set_xlabel("depth z [m]")
    ax.set_ylabel("axial σ [mm]")
    ax.set_title("Kinect V2 axial noise (Fankhauser et al. 2015)")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def pixels_by_primitive(surfaces, figsize=(11, 4)):
    """Box plots of visible pixels per surface (by surface primitive) and per object (by object primitive)."""
    fig, axes = plt.subplots(1, 2, figsize=figsize, constrained_layout=True)
    order = [s.label for s in SurfacePrimitive]
    data = [surfaces.loc[surfaces.surface_primitive == k, "pixels"] for k in order]
    axes[0].boxplot(data, tick_labels=order, showfliers=False)
    axes[0].set_ylabel("pixels per visible surface")
    axes[0].set_yscale("log")
    per_obj = surfaces.groupby(["scene", "object_id", "object_primitive"])["pixels"].sum().reset_index()
    oorder = [o.label for o in ObjectPrimitive]
    axes[1].boxplot([per_obj.loc[per_obj.object_primitive == k, "pixels"] for k in oorder], tick_labels=oorder,
                    showfliers=False)
    axes[1].set_ylabel("pixels per object")
    for a in axes:
        a.grid(alpha=0.3, axis="y")
    return fig


def label_image(labels: np.ndarray, background=None, seed: int = 3) -> np.ndarray:
    """RGB image of an integer label image: each label a random colour, -1 white (or ``background``)."""
    rng = np.random.default_rng(seed)
    n = int(labels.max()) + 1 if labels.size and labels.max() >= 0 else 0
    colors = rng.uniform(0.15, 0.95, (max(n, 1), 3))
    img = np.ones(labels.shape + (3,)) if background is None else np.array(background, float)
    m = labels >= 0
    img[m] = colors[labels[m]]
    return img


def _crop(mask: np.ndarray, pad: int = 8):
    rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    if rows.size == 0:
        return slice(None), slice(None)
    return (slice(max(rows[0] - pad, 0), rows[-1] + pad + 1), slice(max(cols[0] - pad, 0), cols[-1] + pad + 1))


def figure5(scans, segs, titles=("hexahedron", "cylinder", "sphere"), figsize=(11, 7.5)):
    """The paper's Figure 5: step-1 (top row) and step-2 (bottom row) segments, one object per column."""
    fig, axes = plt.subplots(2, len(scans), figsize=figsize, constrained_layout=True)
    for j, (scan, seg, title) in enumerate(zip(scans, segs, titles)):
        crop = _crop(seg.object_label >= 0)
        for i, (labels, step) in enumerate(((seg.step1_label, "step 1"), (seg.segment_label, "step 2"))):
            ax = axes[i, j]
            ax.imshow(label_image(labels)[crop], interpolation="nearest")
            n = len(np.unique(labels[labels >= 0]))
            ax.set_title(f"{title}: {step} ({n} segments)")
            ax.set_xticks([])
            ax.set_yticks([])
    return fig


def segmentation_overlay(scan, seg, figsize=(14, 5)):
    """Colour image (if any), objects and surface segments of one scan; the support is grey."""
    has_rgb = scan.rgb is not None and scan.organized
    n = 3 if has_rgb else 2
    fig, axes = plt.subplots(1, n, figsize=figsize, constrained_layout=True)
    k = 0
    if has_rgb:
        axes[0].imshow(scan.rgb)
        axes[0].set_title("colour")
        k = 1
    for ax, labels, title in ((axes[k], seg.object_label, "objects"), (axes[k + 1], seg.segment_label, "surface segments")):
        img = label_image(labels)
        img[seg.support] = (0.75, 0.75, 0.75)
        ax.imshow(img, interpolation="nearest")
        ax.set_title(f"{title} ({len(np.unique(labels[labels >= 0]))}); support grey")
    for a in axes:
        a.set_xticks([])
        a.set_yticks([])
    return fig


def sweeps(tables: dict, chosen: dict, figsize=(14, 3.6)):
    """One panel per swept threshold: share of surfaces found, over- and under-segmented."""
    fig, axes = plt.subplots(1, len(tables), figsize=figsize, constrained_layout=True, squeeze=False)
    for ax, (name, df) in zip(axes[0], tables.items()):
        ax.plot(df.value, 100 * df.found, "o-", label="found (step 2)")
        ax.plot(df.value, 100 * df.over_segmented, "s--", label="over-segmented")
        ax.plot(df.value, 100 * df.under_segmented, "^--", label="under-segmented")
        ax.axvline(chosen[name], color="k", lw=0.8, ls=":")
        ax.set_xlabel(name)
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("% of visible surfaces")
    axes[0, 0].legend(fontsize=8)
    return fig


def voxel_grids(grids, titles, figsize=(13, 3.6)):
    """3-D renderings of a few occupancy grids side by side."""
    fig = plt.figure(figsize=figsize, constrained_layout=True)
    for i, (g, t) in enumerate(zip(grids, titles)):
        ax = fig.add_subplot(1, len(grids), i + 1, projection="3d")
        ax.voxels(np.asarray(g, bool), facecolors="#4c72b0", edgecolor="#1a2a44", linewidth=0.2)
        ax.set_title(t)
        ax.set_axis_off()
        ax.view_init(elev=25, azim=-60)
    return fig


def training_curves(history, figsize=(11, 3.6)):
    """Loss and accuracy per epoch, training and validation."""
    fig, axes = plt.subplots(1, 2, figsize=figsize, constrained_layout=True)
    axes[0].plot(history.epoch, history.loss, "o-", label="training")
    if "val_loss" in history:
        axes[0].plot(history.epoch, history.val_loss, "s-", label="validation")
    axes[0].set_ylabel("cross-entropy")
    axes[1].plot(history.epoch, 100 * history.accuracy, "o-", label="training")
    if "val_accuracy" in history:
        axes[1].plot(history.epoch, 100 * history.val_accuracy, "s-", label="validation")
    axes[1].set_ylabel("accuracy [%]")
    for a in axes:
        a.set_xlabel("epoch")
        a.grid(alpha=0.3)
        a.legend()
    return fig


def confusion(cm, names, title="", figsize=(5.2, 4.4)):
    """Confusion matrix (rows: truth, columns: prediction) with counts and row shares."""
    cm = np.asarray(cm)
    share = cm / np.maximum(cm.sum(1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            ax.text(j, i, f"{cm[i, j]}\n{100 * share[i, j]:.0f}%", ha="center", va="center",
                    color="white" if share[i, j] > 0.6 else "black", fontsize=8)
    ax.set_xticks(range(len(names)), names, rotation=30, ha="right")
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(title)
    return fig
