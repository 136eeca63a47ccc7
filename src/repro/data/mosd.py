"""Real Kinect recordings with per-point object labels: the modified Object Segmentation Database.

mOSD (Richtsfeld et al. 2012, re-annotated by Alexandrov; BSD licence, attribution in
``data/README.md``): table-top scenes recorded with a first-generation Kinect, 640 x 480,
each point labelled 0 (invalid), 1-9 (the table) or ``10 k + j`` (the ``j``-th disjoint
visible part of object ``k >= 2``). The originals are PCD files whose ``label`` field
Open3D drops, so they are read with ``pypcd4``.

The project keeps a compact copy under ``data/real/mosd/`` (one ``<scene>.npz`` each: the
depth image in millimetres as uint16, the label image, and a small colour thumbnail),
made from the originals by ``python -m repro.data.mosd build SRC`` and checked there
against them: every point comes back to within float32 rounding and every label exactly
(the recordings store depth in whole millimetres on the pixel grid of fx = fy = 525,
cx = 319.5, cy = 239.5). The three unorganized originals (their invalid points dropped)
come back in the raster order of that grid.

Splits: the ``learn`` scenes may train and tune; the ``test`` scenes only report.
"""

from __future__ import annotations

import argparse
import io as _io
import json
import re
import sys
from pathlib import Path

import numpy as np

from .. import cache, paths
from ..camera import KINECT_V1, Intrinsics
from ..io import Scan, ScanFormatError

# The recordings' intrinsics, recovered from the stored points (x = (u - cx) z / fx to 2e-7 m):
# the camera module's first-Kinect camera, which the simulator shares.

GROUPS = {
    "learn": ((0, 16, "boxes"), (17, 24, "stacked boxes"), (25, 32, "occluded"), (33, 44, "cylindric")),
    "test": ((0, 15, "boxes"), (16, 23, "stacked boxes"), (24, 30, "occluded"), (31, 42, "cylindric"),
             (43, 54, "mixed"), (55, 64, "complex")),
}
"""Scene groups of each split, from the database's own description (first, last scene, name)."""

MAX_ERROR_M = 1e-6
"""A compact copy must give every point back to within this (float32 rounding is ~2e-7 m)."""


def data_folder() -> Path:
    """Where the compact copy lives (``data/real/mosd``)."""
    return paths.data_dir() / "real" / "mosd"


def parse_name(scene: str) -> tuple[str, int]:
    """``"test12"`` -> ``("test", 12)``.

    Raises
    ------
    ValueError
        Not a learn/test scene name.
    """
    m = re.fullmatch(r"(learn|test)(\d+)", str(scene))
    if not m:
        raise ValueError(f"{scene!r} is not an mOSD scene name (learnN or testN)")
    return m.group(1), int(m.group(2))


def group(scene: str) -> str:
    """The scene group of ``scene`` (boxes, stacked boxes, occluded, cylindric, mixed, complex)."""
    split, i = parse_name(scene)
    for lo, hi, name in GROUPS[split]:
        if lo <= i <= hi:
            return name
    raise ValueError(f"{scene}: no such scene in the {split} split (0..{GROUPS[split][-1][1]})")


def read_pcd(path) -> dict:
    """An original mOSD PCD file: ``points`` (H, W, 3) or (N, 3) float32 with NaN, ``rgb``, ``label``.

    Raises
    ------
    ScanFormatError
        Missing file, or a PCD without the fields ``label x y z rgba``.
    """
    from pypcd4 import PointCloud

    path = Path(path)
    if not path.is_file():
        raise ScanFormatError(f"{path}: no such file")
    try:
        pc = PointCloud.from_path(path)
        a = pc.numpy(("label", "x", "y", "z", "rgba"))
    except Exception as e:                      # pypcd4 raises several kinds
        raise ScanFormatError(f"{path}: not an mOSD PCD file with label x y z rgba ({type(e).__name__}: {e})") from e
    w, h = int(pc.metadata.width), int(pc.metadata.height)
    rgba = a[:, 4].astype(np.uint32)                # TYPE U: the packed 0x00RRGGBB value
    rgb = np.stack([(rgba >> 16) & 255, (rgba >> 8) & 255, rgba & 255], -1).astype(np.uint8)
    shape = (h, w) if h > 1 else (len(a),)
    return {"points": a[:, 1:4].astype(np.float32).reshape(*shape, 3), "rgb": rgb.reshape(*shape, 3),
            "label": a[:, 0].astype(np.int32).reshape(shape)}


def to_compact(record: dict, intr: Intrinsics = KINECT_V1) -> dict:
    """The compact arrays of a record from :func:`read_pcd`: depth (mm, uint16) and labels on the pixel grid.

    Unorganized files (their NaN points removed) are put back on the grid they were
    projected from; ``organized`` says which kind the original was.
    """
    pts, lab, rgb = record["points"], record["label"], record["rgb"]
    organized = pts.ndim == 3
    flat = pts.reshape(-1, 3)
    ok = np.all(np.isfinite(flat), axis=1)
    pix = np.arange(len(flat)) if organized else _pixels(flat, intr)
    v, u = np.divmod(pix, intr.width)
    depth = np.zeros((intr.height, intr.width), np.uint16)
    label = np.zeros((intr.height, intr.width), np.uint8)
    colour = np.zeros((intr.height, intr.width, 3), np.uint8)
    depth[v[ok], u[ok]] = np.round(flat[ok, 2].astype(np.float64) * 1000).astype(np.uint16)
    if lab.max() > 255:
        raise ValueError(f"label {lab.max()} does not fit the uint8 label image")
    label[v, u] = lab.reshape(-1)
    colour[v, u] = rgb.reshape(-1, 3)
    return {"depth_mm": depth, "label": label, "organized": np.array(organized), "colour": colour}


def points_from_depth(depth_mm: np.ndarray, intr: Intrinsics = KINECT_V1) -> np.ndarray:
    """Organized camera-frame points (H, W, 3) float32, NaN where the depth is 0."""
    z = depth_mm.astype(np.float64) / 1000.0
    v, u = np.mgrid[0:intr.height, 0:intr.width]
    pts = np.stack([(u - intr.cx) * z / intr.fx, (v - intr.cy) * z / intr.fy, z], -1)
    pts[depth_mm == 0] = np.nan
    return pts.astype(np.float32)


def _thumbnail(colour: np.ndarray, width: int = 320) -> bytes:
    """A small JPEG of the colour image (for figures only)."""
    from PIL import Image

    img = Image.fromarray(colour)
    img = img.resize((width, round(width * img.height / img.width)), Image.BILINEAR)
    buf = _io.BytesIO()
    img.save(buf, format="JPEG", quality=80)
    return buf.getvalue()


def write_compact(record: dict, target: Path) -> dict:
    """Write ``target`` (``.npz``) from a :func:`read_pcd` record, check it against the record, return the check."""
    c = to_compact(record)
    arrays = {"depth_mm": c["depth_mm"], "label": c["label"], "organized": c["organized"],
              "thumbnail_jpeg": np.frombuffer(_thumbnail(c["colour"]), np.uint8)}
    cache.write_atomic(target, lambda tmp: cache.save_arrays(arrays, tmp))
    back = cache.load_arrays(target)
    grid = points_from_depth(back["depth_mm"]).reshape(-1, 3)
    pts, lab = record["points"].reshape(-1, 3), record["label"].reshape(-1)
    pix = _pixels(pts) if pts.ndim == 2 and record["points"].ndim == 2 else np.arange(len(pts))
    ok = np.all(np.isfinite(pts), axis=1)
    same_mask = bool(np.array_equal(ok, np.all(np.isfinite(grid[pix]), axis=1)))
    err = float(np.abs(pts[ok] - grid[pix][ok]).max()) if same_mask and ok.any() else float("inf")
    labels_equal = bool(np.array_equal(lab, back["label"].reshape(-1)[pix].astype(np.int32)))
    return {"points": int(ok.sum()), "max_error_m": err, "labels_equal": labels_equal,
            "bytes": target.stat().st_size}


def _pixels(points: np.ndarray, intr: Intrinsics = KINECT_V1) -> np.ndarray:
    """Flat pixel index of each valid point of an unorganized recording (projected back onto the grid)."""
    z = points[:, 2].astype(np.float64)
    u = np.round(points[:, 0] * intr.fx / z + intr.cx).astype(int)
    v = np.round(points[:, 1] * intr.fy / z + intr.cy).astype(int)
    return v * intr.width + u


def load(path_or_scene, grid: bool = False) -> Scan:
    """A scene of the compact copy as a :class:`~repro.io.Scan`.

    ``path_or_scene`` is a ``.npz`` path or a scene name (``"test12"``, looked up in
    :func:`data_folder`). The scan is organized like its original: 640 x 480, or the
    list of valid points for the three unorganized originals; ``grid=True`` keeps those
    three on the 640 x 480 pixel grid too (each of their points lies on its own pixel of
    it, which the compact copy's check confirms), for methods that need image neighbours. ``meta["mosd_label"]``
    holds the labels (same shape as the points), ``labels["object_id"]`` the object part
    of each valid point (the label for labels >= 20, else -1; the original ``test63``
    labels its invalid points 101, kept as it is in ``mosd_label``), ``meta["group"]``
    the scene group.
    """
    f = Path(path_or_scene)
    if f.suffix != ".npz":
        f = data_folder() / f"{path_or_scene}.npz"
        parse_name(str(path_or_scene))
    try:
        z = cache.load_arrays(f)
    except FileNotFoundError as e:
        raise ScanFormatError(f"{f}: no such file (make the compact copy: python -m repro.data.mosd build SRC)") from e
    except Exception as e:
        raise ScanFormatError(f"{f}: not a compact mOSD scene ({type(e).__name__}: {e})") from e
    pts, lab = points_from_depth(z["depth_mm"]), z["label"].astype(np.int32)
    if not bool(z["organized"]) and not grid:
        ok = z["depth_mm"].reshape(-1) > 0
        pts, lab = pts.reshape(-1, 3)[ok], lab.reshape(-1)[ok]
    name = f.stem
    meta = {"source": str(f), "scene": name, "mosd_label": lab, "sensor": "Kinect (first generation)"}
    try:
        meta["group"] = group(name)
    except ValueError:
        pass
    valid = np.all(np.isfinite(pts), axis=-1)
    obj = np.where((lab >= 20) & valid, lab, -1).astype(np.int32)      # test63 labels its invalid points 101
    return Scan(points=pts, intrinsics=KINECT_V1, labels={"object_id": obj}, meta=meta)


def is_compact(path) -> bool:
    """Whether ``path`` is a scene of the compact copy (a ``.npz`` with ``depth_mm`` and ``label`` arrays)."""
    f = Path(path)
    if f.suffix.lower() != ".npz" or not f.is_file():
        return False
    try:
        with np.load(f, allow_pickle=False) as z:
            return {"depth_mm", "label"} <= set(z.files)
    except Exception:                   # not a readable .npz: the scan reader says so
        return False


def thumbnail(path_or_scene) -> np.ndarray:
    """The colour thumbnail of a compact scene (RGB uint8)."""
    from PIL import Image

    f = Path(path_or_scene)
    f = f if f.suffix == ".npz" else data_folder() / f"{path_or_scene}.npz"
    z = cache.load_arrays(f)
    return np.asarray(Image.open(_io.BytesIO(z["thumbnail_jpeg"].tobytes())).convert("RGB"))


def scenes(split: str | None = None) -> list[str]:
    """The scene names of the compact copy (one split or both), in numeric order."""
    names = [f.stem for f in data_folder().glob("*.npz")]
    names = [n for n in names if re.fullmatch(r"(learn|test)\d+", n) and (split is None or n.startswith(split))]
    return sorted(names, key=lambda n: parse_name(n))


def build(src: Path, dst: Path | None = None, progress: bool = True) -> list[dict]:
    """Make the compact copy of every ``learn*.pcd`` / ``test*.pcd`` in ``src``; check each one.

    Raises
    ------
    ValueError
        A copy that does not give its original back (``max_error_m`` above
        :data:`MAX_ERROR_M`, another valid-point mask, or other labels).
    """
    from ..progress import bar

    src, dst = Path(src), Path(dst) if dst else data_folder()
    files = sorted((f for f in src.glob("*.pcd") if re.fullmatch(r"(learn|test)\d+", f.stem)),
                   key=lambda f: parse_name(f.stem))
    if not files:
        raise ValueError(f"{src}: no learnN.pcd or testN.pcd files")
    rows = []
    for f in bar(files, desc="mOSD scenes", enabled=progress):
        check = write_compact(read_pcd(f), dst / f"{f.stem}.npz")
        if not (check["labels_equal"] and check["max_error_m"] <= MAX_ERROR_M):
            raise ValueError(f"{f.name}: the compact copy does not give the original back ({check})")
        rows.append({"scene": f.stem, **check})
    (dst / "checks.json").write_text(json.dumps(rows, indent=1))
    return rows


def main(argv=None) -> int:
    """``python -m repro.data.mosd build SRC [--out DIR]``: the compact copy, checked against the originals."""
    ap = argparse.ArgumentParser(prog="python -m repro.data.mosd", description=main.__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="compact lossless copy of the mOSD PCD files in SRC")
    b.add_argument("src", help="folder with the original learnN.pcd / testN.pcd "
                              "(segmentation/mOSD/ of PCL's data repository)")
    b.add_argument("--out", default=None, help="target folder (default: data/real/mosd)")
    args = ap.parse_args(argv)
    try:
        rows = build(Path(args.src), Path(args.out) if args.out else None)
    except (ValueError, ScanFormatError, OSError) as e:
        print(f"mosd: error: {e}", file=sys.stderr)
        return 2
    size = sum(r["bytes"] for r in rows)
    print(f"mosd: {len(rows)} scenes, {size / 1e6:.1f} MB; every point back to within "
          f"{max(r['max_error_m'] for r in rows):.1e} m, every label equal")
    return 0


if __name__ == "__main__":
    sys.exit(main())
