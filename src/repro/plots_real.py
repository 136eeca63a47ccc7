"""Figures of chapter 9 (real recordings): the contact sheet of our shape labels, the surface rule, failures."""

from __future__ import annotations

import numpy as np

from . import cache
from .data import mosd

PRIMITIVE_COLOURS = {"hexahedron": (0.90, 0.25, 0.20), "cylinder": (0.15, 0.45, 0.95), "sphere": (0.95, 0.75, 0.0),
                     "other": (0.6, 0.6, 0.6)}
"""Outline colour of an object by its label (RGB in 0..1)."""

SURFACE_COLOURS = {0: (0.90, 0.25, 0.20), 1: (0.20, 0.75, 0.25), 2: (0.15, 0.45, 0.95), 3: (0.95, 0.75, 0.0)}
"""Tint of a point by its surface primitive (rectangle, disk, cylindrical surface, spherical cap)."""


def _small_labels(scene: str, shape) -> np.ndarray:
    """mOSD's object per valid pixel (``label // 10``, 0 elsewhere) at the thumbnail's size."""
    z = cache.load_arrays(mosd.data_folder() / f"{scene}.npz")
    lab = z["label"].astype(int)
    obj = np.where((lab >= 20) & (z["depth_mm"] > 0), lab // 10, 0)      # test63 labels invalid points 101
    h, w = shape[:2]
    return obj[:: lab.shape[0] // h, :: lab.shape[1] // w][:h, :w]


def outlined(scene: str, labels, width: int = 1) -> tuple[np.ndarray, list]:
    """The scene's colour thumbnail with every labelled object outlined in its primitive's colour.

    Returns the image (float RGB) and ``(object, row, column, primitive)`` of a point well
    inside each object, where its number can be written.
    """
    from scipy import ndimage

    img = mosd.thumbnail(scene).astype(float) / 255
    obj = _small_labels(scene, img.shape)
    spots = []
    for r in labels.itertuples():
        m = obj == r.object
        if not m.any():
            continue
        edge = m & ~ndimage.binary_erosion(m, iterations=width)
        img[edge] = PRIMITIVE_COLOURS[r.primitive]
        dt = ndimage.distance_transform_edt(m)
        v, u = np.unravel_index(int(dt.argmax()), dt.shape)
        spots.append((int(r.object), int(v), int(u), r.primitive))
    return img, spots


def _objects_crop(img: np.ndarray, mask: np.ndarray, margin: int = 10, aspect: float = 4 / 3):
    """``((top, left), crop)``: the part of ``img`` around ``mask`` (plus ``margin``), widened to ``aspect``."""
    vs, us = np.nonzero(mask)
    if not len(vs):
        return (0, 0), img
    h, w = img.shape[:2]
    v0, v1, u0, u1 = vs.min() - margin, vs.max() + margin, us.min() - margin, us.max() + margin
    ch, cw = v1 - v0, u1 - u0
    if cw < ch * aspect:                       # widen, or heighten, about the centre
        grow = int(ch * aspect - cw) // 2
        u0, u1 = u0 - grow, u1 + grow
    else:
        grow = int(cw / aspect - ch) // 2
        v0, v1 = v0 - grow, v1 + grow
    v0, u0 = max(0, v0), max(0, u0)
    v1, u1 = min(h, v1), min(w, u1)
    return (v0, u0), img[v0:v1, u0:u1]


def contact_sheet(scenes, table, columns: int = 4, title: str = ""):
    """Every scene of ``scenes`` as a thumbnail cropped to its objects, each labelled object outlined and numbered
    in its primitive's colour."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    rows = int(np.ceil(len(scenes) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(1.9 * columns, 1.5 * rows + 0.4), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, s in zip(axes.ravel(), scenes):
        img, spots = outlined(s, table[table.scene == s], width=2)
        (top, left), img = _objects_crop(img, _small_labels(s, img.shape) > 0)
        ax.imshow(img)
        for k, v, u, prim in spots:
            v, u = v - top, u - left
            ax.text(u, v, str(k), fontsize=6.5, color="white", ha="center", va="center",
                    bbox={"boxstyle": "round,pad=0.1", "fc": PRIMITIVE_COLOURS[prim], "ec": "none", "alpha": 0.85})
        ax.set_title(s, fontsize=7, pad=2)
    fig.legend(handles=[Patch(color=c, label=k) for k, c in PRIMITIVE_COLOURS.items() if k != "sphere"],
               loc="lower center", ncol=3, fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 0.97 if title else 1))
    return fig


def surface_truth_examples(scans, columns: int = 3):
    """The surface ground truth of labelled scans (:func:`repro.real_experiment.labelled_scan`) over their colour."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    from .primitives import SurfacePrimitive

    rows = int(np.ceil(len(scans) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 2.6 * rows + 0.4), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, scan in zip(axes.ravel(), scans):
        img = mosd.thumbnail(scan.meta["scene"]).astype(float) / 255
        sp = np.asarray(scan.labels["surface_primitive"])
        sp = sp[:: sp.shape[0] // img.shape[0], :: sp.shape[1] // img.shape[1]][: img.shape[0], : img.shape[1]]
        for k, c in SURFACE_COLOURS.items():
            img[sp == k] = 0.35 * img[sp == k] + 0.65 * np.array(c)
        ax.imshow(img)
        ax.set_title(f"{scan.meta['scene']} ({scan.meta['group']})", fontsize=8)
    fig.legend(handles=[Patch(color=SURFACE_COLOURS[s.value], label=s.label) for s in SurfacePrimitive
                        if s != SurfacePrimitive.SPHERICAL_CAP], loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def object_failures(rows, method: str, columns: int = 4, pad: int = 12):
    """Crops of objects that ``method`` names wrong: the object outlined, its label and the method's answer.

    ``rows`` are rows of :func:`repro.approximation_experiment.object_predictions` with
    ``scene`` and ``mosd_object`` (:func:`repro.real_experiment.with_found_whole`).
    """
    import matplotlib.pyplot as plt
    from scipy import ndimage

    rows = [r for _, r in rows.iterrows()]
    n = max(1, int(np.ceil(len(rows) / columns)))
    fig, axes = plt.subplots(n, columns, figsize=(2.6 * columns, 2.5 * n), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, r in zip(axes.ravel(), rows):
        img = mosd.thumbnail(r["scene"]).astype(float) / 255
        m = _small_labels(r["scene"], img.shape) == r["mosd_object"]
        edge = m & ~ndimage.binary_erosion(m, iterations=1)
        img[edge] = (1.0, 0.0, 1.0)
        vs, us = np.nonzero(m)
        if len(vs):
            img = img[max(0, vs.min() - pad): vs.max() + pad, max(0, us.min() - pad): us.max() + pad]
        ax.imshow(img)
        ax.set_title(f"{r['scene']} #{r['mosd_object']}: {r['truth']}\ncalled {r[method] or 'nothing'}", fontsize=7.5)
    fig.tight_layout()
    return fig


def as_jpeg(fig, dpi: int = 110, quality: int = 82):
    """``fig`` as a JPEG image for the notebook (photographs weigh a fifth of their PNG); the figure is closed."""
    import io

    import matplotlib.pyplot as plt
    from IPython.display import Image
    from PIL import Image as PILImage

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    out = io.BytesIO()
    PILImage.open(io.BytesIO(buf.getvalue())).convert("RGB").save(out, format="JPEG", quality=quality)
    return Image(data=out.getvalue(), format="jpeg")


def rates_beside_paper(table, names: dict | None = None, title: str = ""):
    """One horizontal bar per method: its rate with the 95 % Wilson interval, the paper's rate as a
    black tick where it has one. ``table`` has ``method``, ``rate``, ``ci_low``, ``ci_high`` and
    ``paper_rate``; ``names`` shortens the method names for the axis."""
    import matplotlib.pyplot as plt

    from .plots import PAGE_WIDTH

    names = names or {}
    t = table.reset_index(drop=True)
    y = np.arange(len(t))[::-1]
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH, 0.42 * len(t) + 1.2), constrained_layout=True)
    rate = 100 * t.rate.to_numpy()
    err = np.clip(np.nan_to_num(np.vstack([rate - 100 * t.ci_low.to_numpy(), 100 * t.ci_high.to_numpy() - rate])),
                  0, None)
    ours = t.method.str.startswith("ours").to_numpy()
    ax.barh(y, rate, xerr=err, capsize=3, color=np.where(ours, "#4c72b0", "#c44e52"), height=0.6)
    for yi, r, top in zip(y, rate, 100 * t.ci_high.to_numpy()):    # at the bar's root, or beyond a short bar
        inside = r > 15
        ax.text(1.5 if inside else top + 1, yi, f"{r:.1f}", va="center", fontsize=8,
                color="white" if inside else "black")
    paper = 100 * t.paper_rate.to_numpy(dtype=float)
    has = np.isfinite(paper)
    if has.any():
        ax.scatter(paper[has], y[has], marker="|", s=260, color="black", linewidths=2.5, zorder=3)
    ax.set_yticks(y, [names.get(m, m) for m in t.method], fontsize=8)
    ax.set_xlim(0, 108)
    ax.set_xlabel("named right [%], 95 % Wilson interval; black tick: the paper", fontsize=9)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, axis="x")
    return fig
