"""Figures the notebooks draw (matplotlib; one function per figure kind)."""

from __future__ import annotations

import math
import textwrap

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


def _intrinsics_of(scan):
    from .camera import estimate_intrinsics

    return scan.intrinsics if scan.intrinsics is not None else estimate_intrinsics(scan.points)


def _project(points, intr):
    p = np.asarray(points, float)
    return np.c_[intr.fx * p[:, 0] / p[:, 2] + intr.cx, intr.fy * p[:, 1] / p[:, 2] + intr.cy]


def _background(scan):
    """A pale grey picture of the scene: the colour image where there is one, else the depth."""
    if scan.rgb is not None and scan.organized:
        g = scan.rgb.astype(float).mean(-1) / 255
        img = np.repeat((0.45 + 0.5 * g)[..., None], 3, axis=-1)
        img[~scan.valid] = 1.0
        return img
    z = scan.points[..., 2].astype(float)
    ok = np.isfinite(z)
    img = np.ones(z.shape + (3,))
    if ok.any():
        lo, hi = np.percentile(z[ok], [2, 98])
        g = 0.35 + 0.5 * np.clip((z - lo) / max(hi - lo, 1e-6), 0, 1)
        img[ok] = g[ok][:, None]
    return img


def draw_primitives(ax, scan, result, spacing=0.008, alpha=0.35):
    """Project every fitted primitive's surface points onto the image, coloured as in Figure 9."""
    intr = _intrinsics_of(scan)
    from .fitting import sample_surface

    for o in result.objects:
        if o.fit is None:
            continue
        uv = _project(sample_surface(o.fit, spacing), intr)
        ax.scatter(uv[:, 0], uv[:, 1], s=0.6, c=OBJECT_COLORS[o.primitive], alpha=alpha, linewidths=0)


def draw_grasps(ax, scan, result, length=0.08, best_only=True):
    """Approach arrows (yellow, ending at the approach position) and closing bars (cyan) on the image."""
    intr = _intrinsics_of(scan)
    for o in result.objects:
        for k, g in enumerate(o.grasps[:1] if best_only else o.grasps):
            p0, p1 = g.position - length * g.approach, g.position
            (u0, v0), (u1, v1) = _project(np.stack([p0, p1]), intr)
            ax.annotate("", (u1, v1), (u0, v0), arrowprops=dict(arrowstyle="-|>", color="gold" if g.feasible else "grey",
                                                                lw=1.6))
            q = _project(np.stack([g.position - g.closing * g.width / 2, g.position + g.closing * g.width / 2]), intr)
            ax.plot(q[:, 0], q[:, 1], "-", color="cyan" if g.feasible else "grey", lw=2)


def figure9(scans, results, figsize=None):
    """The paper's Figure 9: (a) input, (b) fitted primitives superimposed, (c) grasp parameters; one row per scene."""
    n = len(scans)
    fig, axes = plt.subplots(n, 3, figsize=figsize or (15, 3.9 * n), constrained_layout=True, squeeze=False)
    for i, (scan, res) in enumerate(zip(scans, results)):
        bg = _background(scan)
        axes[i, 0].imshow(scan.rgb if scan.rgb is not None else bg)
        axes[i, 1].imshow(bg)
        draw_primitives(axes[i, 1], scan, res)
        axes[i, 2].imshow(bg)
        draw_grasps(axes[i, 2], scan, res)
        for j, t in enumerate(("(a) input", "(b) object primitives", "(c) grasp parameters")):
            axes[i, j].set_title(f"scene {i + 1}: {t}", fontsize=10)
            axes[i, j].set_xticks([])
            axes[i, j].set_yticks([])
            h, w = bg.shape[:2]
            axes[i, j].set_xlim(0, w)
            axes[i, j].set_ylim(h, 0)
    _legend(axes[0, 1], OBJECT_COLORS, loc="lower right", fontsize=8)
    return fig


def interactive_view(scan, result, stride: int = 3, spacing: float = 0.01):
    """A plotly 3-D view a reader can turn: the scan's points and the fitted primitives (world frame if known)."""
    import plotly.graph_objects as go

    from .fitting import sample_surface

    T = scan.T_world_camera if scan.T_world_camera is not None else np.eye(4)

    def world(p):
        return np.asarray(p, float) @ T[:3, :3].T + T[:3, 3]

    pts = scan.points[::stride, ::stride].reshape(-1, 3) if scan.organized else scan.points[::stride]
    pts = world(pts[np.all(np.isfinite(pts), axis=1)])
    keep = result.segmentation.object_label[::stride, ::stride].ravel() if scan.organized else \
        result.segmentation.object_label[::stride]
    keep = keep[np.all(np.isfinite(scan.points[::stride, ::stride].reshape(-1, 3) if scan.organized
                                   else scan.points[::stride]), axis=1)]
    data = [go.Scatter3d(x=pts[keep >= 0, 0], y=pts[keep >= 0, 1], z=pts[keep >= 0, 2], mode="markers",
                         marker=dict(size=1.2, color="#555555"), name="object points")]
    for o in result.objects:
        if o.fit is None:
            continue
        s = world(sample_surface(o.fit, spacing))
        data.append(go.Scatter3d(x=s[:, 0], y=s[:, 1], z=s[:, 2], mode="markers",
                                 marker=dict(size=1.5, color=OBJECT_COLORS[o.primitive], opacity=0.5),
                                 name=f"{o.object_label}: {o.primitive.label}"))
        if o.grasps:
            g = o.grasps[0]
            a = world(np.stack([g.position - 0.08 * g.approach, g.position]))
            data.append(go.Scatter3d(x=a[:, 0], y=a[:, 1], z=a[:, 2], mode="lines", line=dict(color="orange", width=6),
                                     showlegend=False))
    fig = go.Figure(data=data)
    fig.update_layout(scene=dict(aspectmode="data"), height=560, margin=dict(l=0, r=0, t=30, b=0),
                      title="turn me: object points (grey), fitted primitives, best approach (orange)")
    return fig


def grasp_rules(cases, figsize=(16, 3.8)):
    """Figure 3 on canonical objects: every grasp candidate as an approach arrow and a closing bar (3-D)."""
    from .fitting import sample_surface

    fig = plt.figure(figsize=figsize, constrained_layout=True)
    for k, (title, fit, grasps, T) in enumerate(cases):
        ax = fig.add_subplot(1, len(cases), k + 1, projection="3d")

        def w(p):
            return np.asarray(p, float) @ T[:3, :3].T + T[:3, 3]

        s = w(sample_surface(fit, 0.012))
        ax.scatter(*s.T, s=1, c=OBJECT_COLORS[fit.primitive], alpha=0.25)
        for i, g in enumerate(grasps):
            p0, p1 = w(g.position - 0.09 * g.approach), w(g.position)
            ax.plot(*np.stack([p0, p1]).T, color="gold" if i else "darkorange", lw=2.5 if i == 0 else 1.4)
            c = w(np.stack([g.position - g.closing * g.width / 2, g.position + g.closing * g.width / 2]))
            ax.plot(*c.T, color="teal", lw=2.5 if i == 0 else 1.0)
        lo, hi = s.min(0) - 0.09, s.max(0) + 0.09
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(0, hi[2])
        ax.set_box_aspect(hi - np.r_[lo[:2], 0])
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_zticks([])
    return fig


def bars_vs_paper(table, title, ylabel="success rate [%]", figsize=(6.5, 4)):
    """Our rates (with 95 % Wilson intervals) beside the paper's, one pair of bars per method."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    x = np.arange(len(table))
    ours = 100 * table.rate.to_numpy()
    err = np.vstack([ours - 100 * table.ci_low.to_numpy(), 100 * table.ci_high.to_numpy() - ours])
    err = np.clip(np.nan_to_num(err), 0, None)          # rounding can put a rate a hair outside its interval
    ax.bar(x - 0.2, ours, 0.4, yerr=err, capsize=4, color="#c44e52", label="this reproduction")
    ax.bar(x + 0.2, 100 * table.paper_rate.to_numpy(), 0.4, color="#8c8c8c", label="paper")
    for i, (a, top, b) in enumerate(zip(ours, 100 * table.ci_high.to_numpy(), 100 * table.paper_rate.to_numpy())):
        ax.text(i - 0.2, top + 1, f"{a:.1f}", ha="center", fontsize=8)
        if np.isfinite(b):
            ax.text(i + 0.2, b + 1, f"{b:.1f}", ha="center", fontsize=8)
    ax.set_xticks(x, [textwrap.fill(m.split(" (")[0], 14) for m in table.method])
    ax.set_ylim(0, 108)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    wrapped = any("\n" in t.get_text() for t in ax.get_xticklabels())
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17 if wrapped else -0.1), ncol=2, fontsize=8, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    return fig


def trial_frames(frames, title: str = "", figsize_per=(3.2, 2.5), ncols: int | None = None):
    """One grasp trial as an image sequence: ``frames`` is a list of ``(caption, rgb)``,
    drawn in rows of ``ncols`` (default: all in one row)."""
    n = max(len(frames), 1)
    cols = min(n, ncols or n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(figsize_per[0] * cols, figsize_per[1] * rows),
                             constrained_layout=True)
    axes = np.atleast_1d(axes).ravel()
    for ax, (caption, img) in zip(axes, frames):
        ax.imshow(img)
        ax.set_title(caption, fontsize=9)
    for ax in axes:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def figure11(table, title="Figure 11: grasp success per object primitive"):
    """Figure 11: our grasp success (95 % Wilson intervals) beside the paper's bars."""
    return bars_vs_paper(table.rename(columns={"primitive": "method"}), title)


def everyday_examples(scans, segs, figsize_per=(4.6, 3.4)):
    """Everyday-object scans, one row each: rendered view, surface ground truth, segments.

    Ground truth in the surface-primitive colours; object pixels without a surface
    primitive (rounded edges, rims) grey. All three panels are cropped to the objects.
    """
    n = len(scans)
    fig, axes = plt.subplots(n, 3, figsize=(3 * figsize_per[0], n * figsize_per[1]), constrained_layout=True,
                             squeeze=False)
    cmap = _surface_cmap()
    for row, scan, seg in zip(axes, scans, segs):
        obj = scan.labels["object_id"] >= 0
        crop = _crop(obj | (seg.object_label >= 0), pad=12)
        truth = np.where(obj, scan.labels["surface_primitive"] + 1, -1).astype(float)
        truth[truth < 0] = np.nan
        row[0].imshow(scan.rgb[crop])
        row[0].set_title("rendered view (YCB meshes)")
        row[1].imshow(np.full(truth.shape, 1.0)[crop], cmap="gray", vmin=0, vmax=1)
        row[1].imshow(truth[crop], cmap=cmap, vmin=-0.5, vmax=4.5, interpolation="nearest")
        row[1].set_title("surface ground truth (grey: none)")
        row[2].imshow(label_image(seg.segment_label)[crop], interpolation="nearest")
        row[2].set_title(f"segments ({len(np.unique(seg.segment_label[seg.segment_label >= 0]))})")
        for a in row:
            a.set_xticks([])
            a.set_yticks([])
    _legend(axes[0, 1], SURFACE_COLORS, fontsize=7, loc="upper right")
    return fig


def rates_side_by_side(tables: dict, title, ylabel="success rate [%]", figsize=(7, 4)):
    """Success rates (95 % Wilson intervals) of the same methods on several test sets.

    ``tables`` maps a test-set name to a table with ``method, rate, ci_low, ci_high``
    rows; methods are matched by name and drawn in the order of the first table.
    """
    names = list(tables)
    methods = list(tables[names[0]].method)
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    width = 0.8 / len(names)
    x = np.arange(len(methods))
    colours = ("#8c8c8c", "#c44e52", "#4c72b0", "#55a868")
    for k, name in enumerate(names):
        t = tables[name].set_index("method").reindex(methods)
        r = 100 * t.rate.to_numpy()
        err = np.clip(np.nan_to_num(np.vstack([r - 100 * t.ci_low.to_numpy(), 100 * t.ci_high.to_numpy() - r])), 0, None)
        pos = x - 0.4 + width * (k + 0.5)
        ax.bar(pos, r, width, yerr=err, capsize=3, color=colours[k % len(colours)], label=name)
        for p, v, top in zip(pos, r, 100 * t.ci_high.to_numpy()):
            if np.isfinite(v):
                ax.text(p, (top if np.isfinite(top) else v) + 1, f"{v:.1f}", ha="center", fontsize=7)
    ax.set_xticks(x, [textwrap.fill(m.split(" (")[0], 14) for m in methods])
    ax.set_ylim(0, 108)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=len(names), fontsize=8, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    return fig


def mesh_grasps(table, title="Grasping everyday objects (YCB meshes, pybullet, JACO2)", figsize=(7, 4)):
    """Grasp success per mesh (95 % Wilson intervals); a black tick marks the rate of the
    primitive the mesh is scored as in chapter 7's Figure 11 (``primitive_rate``)."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    x = np.arange(len(table))
    r = 100 * table.rate.to_numpy()
    err = np.clip(np.vstack([r - 100 * table.ci_low.to_numpy(), 100 * table.ci_high.to_numpy() - r]), 0, None)
    ax.bar(x, r, 0.6, yerr=err, capsize=4, color="#dd8452", label="everyday object")
    if "primitive_rate" in table:
        ref = 100 * table.primitive_rate.to_numpy()
        ax.scatter(x, ref, marker="_", s=900, color="k", zorder=3, label="its primitive in Figure 11 (chapter 7)")
    for i, (v, top) in enumerate(zip(r, 100 * table.ci_high.to_numpy())):
        ax.text(i, top + 1, f"{v:.0f}", ha="center", fontsize=8)
    ax.set_xticks(x, [f"{m.removeprefix('Ycb')}\n({p})" for m, p in zip(table["mesh"], table.primitive)], fontsize=8)
    ax.set_ylim(0, 110)
    ax.set_ylabel("grasp success [%]")
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, fontsize=8, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    return fig
