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


# ----------------------------------------------------------------------------- the sensor, real against simulated

def depth_level_gaps(scan: io.Scan, near: tuple = (0.9, 1.1), resolution_m: float = 1e-4) -> np.ndarray:
    """Gaps (metres) between the depth levels a scan's points take between ``near`` metres.

    A structured-light sensor returns depths in disparity steps, so only some levels
    occur (2-4 mm apart near 1 m for the first Kinect); a time-of-flight sensor's depths
    are continuous. Depths are read to ``resolution_m``.
    """
    z = np.asarray(scan.points)[..., 2]
    z = z[np.isfinite(z) & (z >= near[0]) & (z <= near[1])]
    levels = np.unique(np.round(z / resolution_m).astype(np.int64))
    return np.diff(levels) * resolution_m


def sensor_statistics(scan: io.Scan) -> dict:
    """What a scan's sensor does to a flat table and to object outlines, from the scan alone.

    ``table_rms_mm``: RMS distance of the table's points from the support plane fitted
    to them; ``depth_step_mm``: the median gap between occupied depth levels at
    0.9-1.1 m (:func:`depth_level_gaps`); ``missing_near_objects``: the share of pixels
    without a return within 4 pixels outside an object's outline (where a structured-light
    sensor loses its pattern); ``normal_noise_deg``: the median angle between the
    3 x 3-pixel normals of the table and the plane's normal. Organized scans only.
    """
    import warnings

    from ..camera import dilate
    from ..segmentation import SegmentationWarning, grid_normals, segment

    pts = np.asarray(scan.points, np.float64)
    if pts.ndim != 3:
        raise ValueError("sensor_statistics needs an organized scan (H x W x 3)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan)
    n, c = seg.plane[:3], seg.plane[3]
    valid = np.all(np.isfinite(pts), axis=-1)
    table = seg.support & valid
    dist = pts[table] @ n + c
    obj = seg.object_label >= 0
    ring = dilate(obj, 4) & ~obj
    nrm = grid_normals(pts, table, 1)
    ok = np.all(np.isfinite(nrm), axis=-1) & table
    angle = np.degrees(np.arccos(np.clip(np.abs(nrm[ok] @ n), 0.0, 1.0)))
    gaps = depth_level_gaps(scan)
    return {"table_rms_mm": float(1000 * np.sqrt(np.mean(dist ** 2))) if len(dist) else np.nan,
            "depth_step_mm": float(1000 * np.median(gaps)) if len(gaps) else np.nan,
            "missing_near_objects": float((~valid & ring).sum() / ring.sum()) if ring.any() else np.nan,
            "normal_noise_deg": float(np.median(angle)) if len(angle) else np.nan}

