"""Figures the notebooks draw (matplotlib; one function per figure kind)."""

from __future__ import annotations

import math
import textwrap

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from .camera import axial_sigma
from .primitives import ObjectPrimitive, SurfacePrimitive

plt.rcParams.update({"font.size": 13, "axes.titlesize": 13, "axes.labelsize": 13, "legend.fontsize": 12,
                     "xtick.labelsize": 12, "ytick.labelsize": 12, "figure.titlesize": 14})
"""The book's figures are read at page width (about 700 px): figures at most 7.5 inches
wide (750 px at the notebook's 100 dpi) and 12-14 pt text, so that no label is much
smaller than the body text."""
PAGE_WIDTH = 7.5
"""Width of a full-width figure in inches."""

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


def scan_overview(scan, figsize=(PAGE_WIDTH, 6.6)):
    """Colour image, depth image and surface-primitive ground truth of one scan (2 x 2, the legend in the fourth cell)."""
    fig, axes = plt.subplots(2, 2, figsize=figsize, constrained_layout=True)
    axes = axes.ravel()
    if scan.rgb is not None:
        axes[0].imshow(scan.rgb)
    axes[0].set_title("colour")
    im = axes[1].imshow(scan.points[..., 2], cmap="viridis")
    fig.colorbar(im, ax=axes[1], label="depth z [m]", shrink=0.8)
    axes[1].set_title("depth (white: no return)")
    sp = scan.labels.get("surface_primitive")
    if sp is not None:
        axes[2].imshow(sp.astype(int) + 1, cmap=_surface_cmap(), vmin=0, vmax=4, interpolation="nearest")
    axes[2].set_title("true surface primitive")
    axes[3].axis("off")
    _legend(axes[3], SURFACE_COLORS, loc="center", frameon=False, title="surface primitive")
    for a in axes[:3]:
        a.set_xticks([])
        a.set_yticks([])
    return fig


def point_cloud(scan, stride: int = 3, figsize=(7, 5.6), elev: float = 35, azim: float = -60):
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
    ax.legend(loc="upper left", markerscale=6)
    ax.set_title("points in the desk's frame")
    return fig


def noise_model(z=np.linspace(0.5, 4.5, 100), thetas_deg=(0, 30, 50, 65, 75), figsize=(6.5, 4.3)):
    """Axial noise of the Kinect V2 model against depth, one curve per incidence angle."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    for t in thetas_deg:
        ax.plot(z, 1e3 * axial_sigma(z, math.radians(t)), label=f"θ = {t}°")
    ax.set_xlabel("depth z [m]")
    ax.set_ylabel("axial σ [mm]")
    ax.set_title("axial noise (Fankhauser et al. 2015)")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def pixels_by_primitive(surfaces, figsize=(PAGE_WIDTH, 4.4)):
    """Box plots of visible pixels per surface (by surface primitive) and per object (by object primitive)."""
    fig, axes = plt.subplots(1, 2, figsize=figsize, constrained_layout=True)
    order = [s.label for s in SurfacePrimitive]
    data = [surfaces.loc[surfaces.surface_primitive == k, "pixels"] for k in order]
    axes[0].boxplot(data, tick_labels=[textwrap.fill(o, 11) for o in order], showfliers=False)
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


def figure5(scans, segs, titles=("hexahedron", "cylinder", "sphere"), figsize=(PAGE_WIDTH, 5.6)):
    """The paper's Figure 5: step-1 (top row) and step-2 (bottom row) segments, one object per column."""
    fig, axes = plt.subplots(2, len(scans), figsize=figsize, constrained_layout=True)
    for j, (scan, seg, title) in enumerate(zip(scans, segs, titles)):
        crop = _crop(seg.object_label >= 0)
        for i, (labels, step) in enumerate(((seg.step1_label, "step 1"), (seg.segment_label, "step 2"))):
            ax = axes[i, j]
            ax.imshow(label_image(labels)[crop], interpolation="nearest")
            n = len(np.unique(labels[labels >= 0]))
            ax.set_title(f"{title}\n{step}: {n} segments" if i == 0 else f"{step}: {n} segments")
            ax.set_xticks([])
            ax.set_yticks([])
    return fig


def segmentation_overlay(scan, seg, figsize=None):
    """Colour image (if any), objects and surface segments of one scan; the support is grey."""
    has_rgb = scan.rgb is not None and scan.organized
    n = 3 if has_rgb else 2
    rows = 2 if has_rgb else 1
    fig, axes = plt.subplots(rows, 2, figsize=figsize or (PAGE_WIDTH, 3.3 * rows), constrained_layout=True,
                             squeeze=False)
    axes = axes.ravel()
    k = 0
    if has_rgb:
        axes[0].imshow(scan.rgb)
        axes[0].set_title("colour")
        k = 1
    for ax, labels, title in ((axes[k], seg.object_label, "objects"), (axes[k + 1], seg.segment_label, "surface segments")):
        img = label_image(labels)
        img[seg.support] = (0.75, 0.75, 0.75)
        ax.imshow(img, interpolation="nearest")
        ax.set_title(f"{title} ({len(np.unique(labels[labels >= 0]))})")
    for a in axes[:n]:
        a.set_xticks([])
        a.set_yticks([])
    for a in axes[n:]:
        a.axis("off")
        a.text(0.05, 0.5, "grey: the support plane\none colour per object\nor segment", va="center")
    return fig


def sweeps(tables: dict, chosen: dict, figsize=None, ncols: int = 3):
    """One panel per swept threshold (``ncols`` a row): share of surfaces found, over- and under-segmented."""
    rows = -(-(len(tables) + 1) // ncols)
    fig, axes = plt.subplots(rows, ncols, figsize=figsize or (PAGE_WIDTH, 2.8 * rows), constrained_layout=True,
                             squeeze=False, sharey=True)
    axes = axes.ravel()
    for ax, (name, df) in zip(axes, tables.items()):
        ax.plot(df.value, 100 * df.found, "o-", label="found (step 2)")
        ax.plot(df.value, 100 * df.over_segmented, "s--", label="over-segmented")
        ax.plot(df.value, 100 * df.under_segmented, "^--", label="under-segmented")
        ax.axvline(chosen[name], color="k", lw=0.8, ls=":")
        ax.set_xlabel(name)
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
    for k in range(0, len(axes), ncols):
        axes[k].set_ylabel("% of surfaces")
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[len(tables):]:
        ax.axis("off")
    axes[len(tables)].legend(handles + [plt.Line2D([], [], color="k", lw=0.8, ls=":")], labels + ["our choice"],
                             loc="center", frameon=False)
    return fig


def voxel_grids(grids, titles, figsize=None, ncols: int = 2):
    """3-D renderings of a few occupancy grids, ``ncols`` a row."""
    rows = -(-len(grids) // ncols)
    fig = plt.figure(figsize=figsize or (6.4, 3.3 * rows), constrained_layout=True)
    for i, (g, t) in enumerate(zip(grids, titles)):
        ax = fig.add_subplot(rows, ncols, i + 1, projection="3d")
        ax.voxels(np.asarray(g, bool), facecolors="#4c72b0", edgecolor="#1a2a44", linewidth=0.2)
        ax.set_title(t)
        ax.set_axis_off()
        ax.view_init(elev=25, azim=-60)
    return fig


def training_curves(history, figsize=(PAGE_WIDTH, 3.4)):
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


def _confusion_on(ax, cm, names, title=""):
    cm = np.asarray(cm)
    share = cm / np.maximum(cm.sum(1, keepdims=True), 1)
    ax.imshow(share, cmap="Blues", vmin=0, vmax=1)
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            ax.text(j, i, f"{cm[i, j]}\n{100 * share[i, j]:.0f}%", ha="center", va="center",
                    color="white" if share[i, j] > 0.6 else "black", fontsize=11)
    wrapped = [textwrap.fill(n, 11) for n in names]
    slant = {"rotation": 30, "ha": "right", "rotation_mode": "anchor"} if len(names) > 3 else {}   # long names touch
    ax.set_xticks(range(len(names)), wrapped, fontsize=11, **slant)
    ax.set_yticks(range(len(names)), wrapped, fontsize=11)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(title)


def confusion(cm, names, title="", figsize=(5.4, 4.6)):
    """Confusion matrix (rows: truth, columns: prediction) with counts and row shares."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    _confusion_on(ax, cm, names, title)
    return fig


def confusions(matrices, names, size=(PAGE_WIDTH / 2, 3.9), ncols: int = 2):
    """Several confusion matrices, ``ncols`` a row: ``matrices`` is a list of ``(title, cm)``."""
    rows = -(-len(matrices) // ncols)
    fig, axes = plt.subplots(rows, ncols, figsize=(size[0] * ncols, size[1] * rows),
                             constrained_layout=True, squeeze=False)
    axes = axes.ravel()
    for ax, (title, cm) in zip(axes, matrices):
        _confusion_on(ax, cm, names, title)
    for ax in axes[len(matrices):]:
        ax.axis("off")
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


FIGURE9_PANELS = {"a": "(a) input", "b": "(b) object primitives", "c": "(c) grasp parameters"}
"""The panels of the paper's Figure 9, by letter."""


def _object_window(scan, results_objects_mask, pad: int = 24):
    """Rows and columns of the image around the objects (the whole image where none is found)."""
    if results_objects_mask is None or not np.any(results_objects_mask):
        return 0, scan.points.shape[0], 0, scan.points.shape[1]
    rows, cols = np.flatnonzero(results_objects_mask.any(1)), np.flatnonzero(results_objects_mask.any(0))
    h, w = results_objects_mask.shape
    return max(rows[0] - pad, 0), min(rows[-1] + pad, h), max(cols[0] - pad, 0), min(cols[-1] + pad, w)


def figure9(scans, results, figsize=None, panels: str = "abc", crop: bool = True):
    """The paper's Figure 9, one row per scene: (a) input, (b) fitted primitives superimposed,
    (c) grasp parameters; ``panels`` picks the columns (e.g. ``"ab"``).

    With ``crop`` each scene is shown around its objects (the desk's far end and the room
    take most of a 512 x 424 frame); a panel with a single column lays the scenes side by side.
    """
    n, cols = len(scans), list(panels)
    side_by_side = len(cols) == 1
    nrows, ncols = (-(-n // 2), min(n, 2)) if side_by_side else (n, len(cols))
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize or (PAGE_WIDTH * max(ncols, 2) / 2, 3.0 * nrows + 0.8),
                             constrained_layout=True, squeeze=False)
    axes_flat = axes.ravel()
    for ax in axes_flat[n:] if side_by_side else ():
        ax.axis("off")
    for i, (scan, res) in enumerate(zip(scans, results)):
        bg = _background(scan)
        labels = res.segmentation.object_label
        r0, r1, c0, c1 = _object_window(scan, labels >= 0 if crop and scan.organized else None)
        for j, letter in enumerate(cols):
            ax = axes_flat[i] if side_by_side else axes[i, j]
            if letter == "a":
                ax.imshow(scan.rgb if scan.rgb is not None else bg)
            else:
                ax.imshow(bg)
                (draw_primitives if letter == "b" else draw_grasps)(ax, scan, res)
            ax.set_title(f"scene {i + 1}" if side_by_side else
                         (f"scene {i + 1}: {FIGURE9_PANELS[letter]}" if n > 1 else FIGURE9_PANELS[letter]))
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_xlim(c0, c1)
            ax.set_ylim(r1, r0)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = []
    if "b" in cols:
        handles += [Patch(color=c, label=k.label) for k, c in OBJECT_COLORS.items()]
    if "c" in cols:
        handles += [Line2D([], [], color="gold", lw=2, marker=">", label="approach"),
                    Line2D([], [], color="cyan", lw=2.5, label="closing direction, width"),
                    Line2D([], [], color="grey", lw=2, label="too wide for the hand")]
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=3, frameon=False)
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


def bars_vs_paper(table, title, ylabel="success rate [%]", figsize=(6.8, 4.6)):
    """Our rates (with 95 % Wilson intervals) beside the paper's, one pair of bars per method."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    x = np.arange(len(table))
    ours = 100 * table.rate.to_numpy()
    err = np.vstack([ours - 100 * table.ci_low.to_numpy(), 100 * table.ci_high.to_numpy() - ours])
    err = np.clip(np.nan_to_num(err), 0, None)          # rounding can put a rate a hair outside its interval
    ax.bar(x - 0.2, ours, 0.4, yerr=err, capsize=4, color="#c44e52", label="this reproduction")
    ax.bar(x + 0.2, 100 * table.paper_rate.to_numpy(), 0.4, color="#8c8c8c", label="paper")
    for i, (a, top, b) in enumerate(zip(ours, 100 * table.ci_high.to_numpy(), 100 * table.paper_rate.to_numpy())):
        ax.text(i - 0.2, top + 1, f"{a:.1f}", ha="center", fontsize=11)
        if np.isfinite(b):
            ax.text(i + 0.2, b + 1, f"{b:.1f}", ha="center", fontsize=11)
    many = len(table) > 4           # five or more methods: narrower names, or neighbours touch
    names = [textwrap.fill(m.split(" (")[0], 12 if many else 14, break_long_words=False) for m in table.method]
    ax.set_xticks(x, names, fontsize=10 if many else None)
    ax.set_ylim(0, 108)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    wrapped = any("\n" in t.get_text() for t in ax.get_xticklabels())
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17 if wrapped else -0.1), ncol=2, fontsize=11, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    return fig


def ablation_bars(table, figsize=(PAGE_WIDTH, 7)):
    """The ablation table as horizontal bars: surface and object success per setting, with our
    RANSAC's surface rate on the same segments as a black tick where it was measured."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    y = np.arange(len(table))[::-1]
    ax.barh(y + 0.2, 100 * table.surface_rate, 0.4, color="#c44e52", label="surface primitives right")
    ax.barh(y - 0.2, 100 * table.object_rate, 0.4, color="#4c72b0", label="object primitives right")
    if "ransac_surface_rate" in table:
        r = 100 * table.ransac_surface_rate.to_numpy(float)
        ok = np.isfinite(r)
        ax.plot(r[ok], y[ok] + 0.2, "k|", ms=16, mew=2.5, label="our RANSAC, same segments")
    ax.set_yticks(y, [textwrap.fill(s, 30) for s in table.setting])
    ax.set_xlim(0, 100)
    ax.set_xlabel("success rate [%]")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(loc="upper center", bbox_to_anchor=(0.3, -0.09), ncol=1, frameon=False)
    return fig


def stage_budgets(stages, frame_budget: float, figsize=(PAGE_WIDTH, 2.9)):
    """Where a frame's time goes: per frame kind, the measured stage means stacked beside
    the budgets they should fit (``stages``: :func:`repro.benchmarks.stage_times`), with
    the frame's target as a line."""
    kinds = list(dict.fromkeys(stages.frames))
    names = list(dict.fromkeys(stages.stage))
    colours = dict(zip(names, ("#4c72b0", "#c44e52", "#55a868", "#8172b2", "#ccb974")))
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    labels, y = [], 0
    for kind in kinds:
        t = stages[stages.frames == kind].set_index("stage")
        for col, what, alpha in (("ms", "measured", 1.0), ("budget_ms", "budget", 0.45)):
            left = 0.0
            for name in names:
                if name in t.index:
                    w = float(t.loc[name, col])
                    ax.barh(y, w, left=left, color=colours[name], alpha=alpha, edgecolor="white",
                            label=name if y == 0 else None)
                    if w >= 6:
                        ax.text(left + w / 2, y, f"{w:.0f}", ha="center", va="center", fontsize=8, color="white")
                    left += w
            ax.text(left + 1, y, f"{left:.0f} ms", va="center", fontsize=9)
            labels, y = labels + [f"{kind}: {what}"], y + 1
    ax.axvline(frame_budget, color="black", lw=1, ls="--")
    ax.set_yticks(range(len(labels)), labels)
    ax.invert_yaxis()
    ax.set_xlabel("milliseconds per frame (means of the stages)")
    ax.set_xlim(0, 1.15 * max(frame_budget, stages.groupby("frames").ms.sum().max()))
    ax.legend(ncol=len(names), loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False, fontsize=9)
    return fig
