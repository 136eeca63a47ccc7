"""What the simulated scans hold: chapter 1's tables of objects and surfaces."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import io
from ..primitives import ObjectPrimitive, SurfacePrimitive


def surface_table(scan: io.Scan, scene: int | None = None) -> pd.DataFrame:
    """One row per visible true surface: object, surface, primitives and pixel count."""
    lab = scan.labels
    sid = lab["surface_id"].ravel()
    m = sid >= 0
    ids, first, counts = np.unique(sid[m], return_index=True, return_counts=True)
    obj = lab["object_id"].ravel()[m][first]
    sp = lab["surface_primitive"].ravel()[m][first]
    op = lab["object_primitive"].ravel()[m][first]
    return pd.DataFrame({
        "scene": scene if scene is not None else scan.meta.get("seed", -1),
        "object_id": obj, "surface_id": ids,
        "object_primitive": [ObjectPrimitive(int(x)).label for x in op],
        "surface_primitive": [SurfacePrimitive(int(x)).label for x in sp],
        "pixels": counts,
    })


def surface_statistics(scans) -> pd.DataFrame:
    """Concatenated :func:`surface_table` of many scans."""
    return pd.concat([surface_table(s) for s in scans], ignore_index=True)


def summarize(surfaces: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Pixels per object (by object primitive) and per surface (by surface primitive).

    Returns
    -------
    objects, surfaces : pandas.DataFrame
        Count, median, 10th and 90th percentile of pixels, and visible surfaces per object.
    """
    per_obj = surfaces.groupby(["scene", "object_id", "object_primitive"], as_index=False).agg(
        pixels=("pixels", "sum"), surfaces=("surface_id", "size"))

    def stats(df, key):
        g = df.groupby(key)
        out = pd.DataFrame({"count": g.size(), "median_pixels": g["pixels"].median(),
                            "p10_pixels": g["pixels"].quantile(0.1), "p90_pixels": g["pixels"].quantile(0.9)})
        return out

    o = stats(per_obj, "object_primitive")
    o["mean_visible_surfaces"] = per_obj.groupby("object_primitive")["surfaces"].mean()
    return o.reset_index(), stats(surfaces, "surface_primitive").reset_index()
