"""Figures of the object split (chapter 2): rates per scene group, and hard cases side by side."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

SPLIT_COLOURS = ("#8c8c8c", "#9ecae1", "#1f77b4", "#08306b")
"""Euclidean clustering (grey, the paper's), the convexity split (light blue, ours),
the convexity split with stack cuts (blue, ours) and that with the support band chosen
for recordings (dark blue, ours)."""


def split_rates(table, groups, methods, title: str, measure: str = "found_whole"):
    """Grouped bars: ``measure`` of each method in each group (a table from :func:`repro.eval.objects.split_table`)."""
    fig, ax = plt.subplots(figsize=(7.5 + 1.8 * max(len(methods) - 2, 0), 4.6))
    x = np.arange(len(groups))
    w = 0.8 / len(methods)
    crowded = len(methods) > 2                       # three labels side by side overlap: turn them
    for i, (m, colour) in enumerate(zip(methods, SPLIT_COLOURS)):
        t = table[table.method == m].set_index("group")
        vals = [100 * float(t[measure].get(g, np.nan)) for g in groups]
        bars = ax.bar(x + (i - (len(methods) - 1) / 2) * w, vals, w, color=colour, label=m)
        ax.bar_label(bars, fmt="%.0f", fontsize=9 if crowded else 10.5, padding=2, rotation=90 if crowded else 0)
    labels = [f"{g.replace(' ', chr(10))}\n({int(table[(table.group == g)].objects.iloc[0])})" for g in groups]
    ax.set_xticks(x, labels)
    ax.set_ylabel("objects found whole (%)" if measure == "found_whole" else measure)
    ax.set_ylim(0, 118 if crowded else 110)
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=len(methods) if len(methods) <= 3 else 2,
              frameon=False)
    fig.tight_layout()
    return fig


def crop_to(mask: np.ndarray, margin: int = 8) -> tuple[slice, slice]:
    """The image window around the true pixels of ``mask``, ``margin`` pixels wider on every side.

    >>> m = np.zeros((20, 30), bool); m[5:8, 10:12] = True
    >>> crop_to(m, 2)
    (slice(3, 9, None), slice(8, 13, None))
    """
    ys, xs = np.nonzero(mask)
    if not len(ys):
        return slice(None), slice(None)
    return (slice(max(int(ys.min()) - margin, 0), int(ys.max()) + margin),
            slice(max(int(xs.min()) - margin, 0), int(xs.max()) + margin))


def split_examples(rows, titles=("colour", "Euclidean clustering", "convexity split")):
    """One row per scene: an image and the object labels of each split (``rows``: ``(name, image, labels...)``)."""
    fig, axes = plt.subplots(len(rows), len(titles), figsize=(2.5 * len(titles), 2.2 * len(rows) + 0.4), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for r, (name, image, *labels) in enumerate(rows):
        axes[r, 0].imshow(image)
        axes[r, 0].set_ylabel(name, fontsize=11)
        for c, lab in enumerate(labels, start=1):
            lab = np.asarray(lab, float)
            shown = np.where(lab >= 0, lab % 10, np.nan)
            axes[r, c].imshow(shown, cmap=cmap, vmin=0, vmax=9, interpolation="nearest")
            axes[r, c].set_xlabel(f"{int(np.nanmax(lab)) + 1 if np.isfinite(np.nanmax(lab)) else 0} objects",
                                  fontsize=11)
        for c in range(len(titles)):
            axes[r, c].set_xticks([])
            axes[r, c].set_yticks([])
            if r == 0:
                axes[r, c].set_title(titles[c].replace(" ", "\n", 1) if len(titles[c]) > 16 else titles[c], fontsize=12)
    fig.tight_layout()
    return fig
