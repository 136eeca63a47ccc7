"""Figures of the grasp rules, the grasping experiment and the everyday objects (chapters 5, 7 and 8)."""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np

from .plots import OBJECT_COLORS, PAGE_WIDTH, SURFACE_COLORS, _crop, _surface_cmap, bars_vs_paper, label_image


def grasp_rules(cases, ncols: int = 2, size: float = PAGE_WIDTH / 2):
    """Figure 3 on canonical objects: every grasp candidate as an approach arrow and a
    closing bar (3-D), one panel per object, ``ncols`` panels a row."""
    from matplotlib.lines import Line2D

    from .fitting import sample_surface

    rows = -(-len(cases) // ncols)
    fig = plt.figure(figsize=(size * ncols, size * rows), constrained_layout=True)
    for k, (title, fit, grasps, T) in enumerate(cases):
        ax = fig.add_subplot(rows, ncols, k + 1, projection="3d")

        def w(p):
            return np.asarray(p, float) @ T[:3, :3].T + T[:3, 3]

        s = w(sample_surface(fit, 0.012))
        ax.scatter(*s.T, s=4, c=OBJECT_COLORS[fit.primitive], alpha=0.35, linewidths=0)
        for i, g in enumerate(grasps):
            p0, p1 = w(g.position - 0.09 * g.approach), w(g.position)
            colour = "darkorange" if i == 0 else "gold"
            ax.quiver(*p0, *(p1 - p0), color=colour, lw=3 if i == 0 else 1.6, arrow_length_ratio=0.3)
            c = w(np.stack([g.position - g.closing * g.width / 2, g.position + g.closing * g.width / 2]))
            ax.plot(*c.T, color="teal", lw=3 if i == 0 else 1.2)
        lo, hi = s.min(0) - 0.09, s.max(0) + 0.09
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(0, hi[2])
        ax.set_box_aspect(hi - np.r_[lo[:2], 0], zoom=1.25)
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_zticks([])
    handles = [Line2D([], [], color="darkorange", lw=3, marker=">", label="best-ranked approach"),
               Line2D([], [], color="gold", lw=1.6, marker=">", label="other candidate approaches"),
               Line2D([], [], color="teal", lw=3, label="closing direction and opening width"),
               *[Line2D([], [], color=c, marker="o", ls="", label=f"{p.label} surface") for p, c in OBJECT_COLORS.items()]]
    if len(cases) % ncols:
        ax = fig.add_subplot(rows, ncols, rows * ncols)
        ax.axis("off")
        ax.legend(handles=handles, loc="center", frameon=False)
    else:
        fig.legend(handles=handles, loc="outside lower center", ncol=3)
    return fig


def trial_frames(frames, title: str = "", figsize_per=(PAGE_WIDTH / 3, 2.2), ncols: int | None = 3,
                 title_size: float | None = None):
    """One grasp trial as an image sequence: ``frames`` is a list of ``(caption, rgb)``,
    drawn in rows of ``ncols`` (default: all in one row); ``title_size``: the captions'
    font size (default: matplotlib's)."""
    n = max(len(frames), 1)
    cols = min(n, ncols or n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(figsize_per[0] * cols, figsize_per[1] * rows),
                             constrained_layout=True)
    axes = np.atleast_1d(axes).ravel()
    for ax, (caption, img) in zip(axes, frames):
        ax.imshow(img)
        ax.set_title(caption, fontsize=title_size)
    for ax in axes:
        ax.axis("off")
    if title:
        fig.suptitle(textwrap.fill(title, 70), fontsize=13)
    return fig


def trial_strips(strips, figsize_per=(PAGE_WIDTH / 3, 2.2), ncols: int = 3):
    """Several trials in one figure, one block each, ``ncols`` frames a row: ``strips`` is a
    list of ``(title, frames)`` (``frames`` as in :func:`trial_frames`). ``None`` when there
    is nothing to draw."""
    strips = [(t, f) for t, f in strips if f]
    if not strips:
        return None
    rows = [-(-len(f) // ncols) for _, f in strips]
    heights = [figsize_per[1] * r + 0.7 for r in rows]
    fig = plt.figure(figsize=(figsize_per[0] * ncols, sum(heights)), constrained_layout=True)
    subs = np.atleast_1d(fig.subfigures(len(strips), 1, height_ratios=heights))
    for sub, (title, frames), r in zip(subs, strips, rows):
        axes = np.atleast_1d(sub.subplots(r, ncols)).ravel()
        for ax, (caption, img) in zip(axes, frames):
            ax.imshow(img)
            ax.set_title(caption)
        for ax in axes:
            ax.axis("off")
        sub.suptitle(textwrap.fill(title, 70), fontsize=13)
    return fig


def figure11(table, title="Figure 11: grasp success per object primitive"):
    """Figure 11: our grasp success (95 % Wilson intervals) beside the paper's bars."""
    return bars_vs_paper(table.rename(columns={"primitive": "method"}), title)


def mesh_grasps(table, title="Grasping everyday objects (YCB meshes, JACO2)", figsize=(PAGE_WIDTH, 5.2),
                improved=None, labels=("the paper's rules", "with the box fallback (ours)")):
    """Grasp success per mesh (95 % Wilson intervals); a black tick marks the rate of the
    primitive the mesh is scored as in chapter 7's Figure 11 (``primitive_rate``). With
    ``improved`` (the same table for another setting), two bars per mesh, named ``labels``."""
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    x = np.arange(len(table))
    sets = [(table, "#dd8452", labels[0])] + ([(improved.set_index("mesh").reindex(table["mesh"]).reset_index(),
                                                "#55a868", labels[1])] if improved is not None else [])
    width = 0.8 / len(sets)
    for k, (t, colour, label) in enumerate(sets):
        pos = x - 0.4 + width * (k + 0.5)
        r = 100 * t.rate.to_numpy()
        err = np.clip(np.vstack([r - 100 * t.ci_low.to_numpy(), 100 * t.ci_high.to_numpy() - r]), 0, None)
        ax.bar(pos, r, width, yerr=err, capsize=3, color=colour, label=label if improved is not None else "everyday object")
        for p, v, top in zip(pos, r, 100 * t.ci_high.to_numpy()):
            ax.text(p, top + 1, f"{v:.0f}", ha="center", fontsize=9 if improved is not None else 11)
    if "primitive_rate" in table:
        ref = 100 * table.primitive_rate.to_numpy()
        ax.scatter(x, ref, marker="_", s=500, color="k", zorder=3, label="its primitive in Figure 11 (chapter 7)")
    ax.set_xticks(x, [f"{m.removeprefix('Ycb')}\n({p})" for m, p in zip(table["mesh"], table.primitive)], fontsize=9,
                  rotation=35 if len(table) > 6 else 0, ha="right" if len(table) > 6 else "center")
    ax.set_ylim(0, 112)
    ax.set_ylabel("grasp success [%]")
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.32 if len(table) > 6 else -0.2), ncol=2, fontsize=10,
              frameon=False)
    ax.grid(alpha=0.3, axis="y")
    return fig


def everyday_examples(scans, segs, figsize_per=(PAGE_WIDTH / 3, 2.4)):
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
        row[0].set_title("rendered view")
        row[1].imshow(np.full(truth.shape, 1.0)[crop], cmap="gray", vmin=0, vmax=1)
        row[1].imshow(truth[crop], cmap=cmap, vmin=-0.5, vmax=4.5, interpolation="nearest")
        row[1].set_title("true surfaces")
        row[2].imshow(label_image(seg.segment_label)[crop], interpolation="nearest")
        row[2].set_title(f"segments ({len(np.unique(seg.segment_label[seg.segment_label >= 0]))})")
        for a in row:
            a.set_xticks([])
            a.set_yticks([])
    from matplotlib.patches import Patch

    fig.legend(handles=[Patch(color=c, label=k.label) for k, c in SURFACE_COLORS.items()]
               + [Patch(color="#dddddd", label="no primitive")], loc="outside lower center", ncol=3, frameon=False)
    return fig


def rates_side_by_side(tables: dict, title, ylabel="success rate [%]", figsize=(PAGE_WIDTH, 4.8)):
    """Success rates (95 % Wilson intervals) of the same methods on several test sets.

    ``tables`` maps a test-set name to a table with ``method, rate, ci_low, ci_high``
    rows; methods are matched by name and drawn in the order of the first table, then any
    that only later tables have (a test set without one leaves its bar out).
    """
    names = list(tables)
    methods = list(dict.fromkeys(m for t in tables.values() for m in t.method))
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    width = 0.8 / len(names)
    small = 11 if len(methods) <= 5 else 9           # more groups, narrower bars: smaller labels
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
                ax.text(p, (top if np.isfinite(top) else v) + 1, f"{v:.1f}", ha="center", fontsize=small)
    ax.set_xticks(x, [textwrap.fill(m.split(" (")[0], 12) for m in methods], fontsize=small + 1)
    ax.set_ylim(0, 108)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=1, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    return fig
