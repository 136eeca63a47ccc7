"""Scans in memory (:class:`Scan`) and on disk (our ``.npz`` layout, PCD and PLY via Open3D).

The ``.npz`` layout (written by ``repro simulate``)::

    points             (H, W, 3) float32  camera frame, metres, NaN where invalid
    intrinsics         (6,)      float64  fx, fy, cx, cy, width, height
    T_world_camera     (4, 4)    float64  camera-to-world transform
    object_id          (H, W)    int32    -1 = none (desk, background, invalid)
    surface_id         (H, W)    int32    -1 = none; 8 * object_id + face
    surface_primitive  (H, W)    int8     0 rectangle, 1 disk, 2 cylindrical surface, 3 spherical cap, -1 none
    object_primitive   (H, W)    int8     0 hexahedron, 1 cylinder, 2 sphere, -1 none
    rgb                (H, W, 3) uint8    optional colour image
    meta               ()        str      optional JSON: seed, configuration, object list, desk plane

Only ``points`` is required; a file without ground truth is a plain scan.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from .camera import Intrinsics

LABEL_KEYS = ("object_id", "surface_id", "surface_primitive", "object_primitive")
_LABEL_DTYPES = {"object_id": np.int32, "surface_id": np.int32,
                 "surface_primitive": np.int8, "object_primitive": np.int8}


class ScanFormatError(ValueError):
    """A scan file is missing, unreadable or does not hold what a scan must hold."""


@dataclasses.dataclass(eq=False)
class Scan:
    """One depth view.

    Attributes
    ----------
    points : numpy.ndarray
        ``(H, W, 3)`` organized or ``(N, 3)`` unorganized camera-frame points, metres;
        NaN marks invalid pixels.
    intrinsics : Intrinsics or None
        Known for simulated scans, ``None`` for foreign files.
    T_world_camera : numpy.ndarray or None
        Camera-to-world transform (4 x 4) where known.
    labels : dict
        Ground truth per pixel, keys from :data:`LABEL_KEYS` (empty for real scans).
    rgb : numpy.ndarray or None
        ``(H, W, 3)`` uint8 colour, where known.
    meta : dict
        Anything else (seed, configuration, objects, source file).
    """

    points: np.ndarray
    intrinsics: Intrinsics | None = None
    T_world_camera: np.ndarray | None = None
    labels: dict = dataclasses.field(default_factory=dict)
    rgb: np.ndarray | None = None
    meta: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        p = np.asarray(self.points)
        if p.ndim not in (2, 3) or p.shape[-1] != 3:
            raise ScanFormatError(f"points must be (H, W, 3) or (N, 3), got shape {p.shape}")
        self.points = p.astype(np.float32, copy=False)
        for k, v in self.labels.items():
            if k not in _LABEL_DTYPES:
                raise ScanFormatError(f"unknown label array {k!r}; expected one of {LABEL_KEYS}")
            if np.shape(v) != self.points.shape[:-1]:
                raise ScanFormatError(f"label {k} has shape {np.shape(v)}, points {self.points.shape[:-1]}")

    @property
    def organized(self) -> bool:
        """True for an image-shaped (H, W, 3) cloud."""
        return self.points.ndim == 3

    @property
    def valid(self) -> np.ndarray:
        """Mask of points with finite coordinates (same shape as the image / point list)."""
        return np.all(np.isfinite(self.points), axis=-1)

    @property
    def has_ground_truth(self) -> bool:
        """True when every label array is present."""
        return all(k in self.labels for k in LABEL_KEYS)


@contextlib.contextmanager
def quiet_c_output():
    """Silence what C code writes to the process's stdout/stderr (file descriptors 1, 2)."""
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except (AttributeError, ValueError):
            pass
    saved = []
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        for fd in (1, 2):
            saved.append((fd, os.dup(fd)))
            os.dup2(null, fd)
        os.close(null)
    except OSError:                                 # no real descriptors (embedded use): skip
        pass
    try:
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)


def open3d():
    """Import Open3D without its start-up chatter (in Jupyter it announces its web visualizer)."""
    import io as _io

    if "open3d" in sys.modules:
        return sys.modules["open3d"]
    with contextlib.redirect_stdout(_io.StringIO()), quiet_c_output():
        import open3d as o3d
    return o3d


def _atomic_write(path: Path, write) -> None:
    """Write through a temporary file in the same folder, so a failure leaves no half file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_npz(scan: Scan, path) -> Path:
    """Write ``scan`` in the ``.npz`` layout above (compressed, atomically)."""
    path = Path(path)
    if path.suffix != ".npz":
        raise ScanFormatError(f"scan files are written as .npz, got {path.name}")
    arrays = {"points": scan.points.astype(np.float32)}
    if scan.intrinsics is not None:
        arrays["intrinsics"] = scan.intrinsics.to_array()
    if scan.T_world_camera is not None:
        arrays["T_world_camera"] = np.asarray(scan.T_world_camera, np.float64)
    for k, v in scan.labels.items():
        arrays[k] = np.asarray(v, _LABEL_DTYPES[k])
    if scan.rgb is not None:
        arrays["rgb"] = np.asarray(scan.rgb, np.uint8)
    if scan.meta:
        arrays["meta"] = np.array(json.dumps(scan.meta))

    def write(tmp):
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)

    _atomic_write(path, write)
    return path


def _load_npz(path: Path) -> Scan:
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as e:  # zipfile / pickle / value errors all mean "not a scan file"
        raise ScanFormatError(f"{path}: not a readable .npz scan ({type(e).__name__}: {e})") from e
    if "points" not in data:
        raise ScanFormatError(f"{path}: no 'points' array (found {sorted(data)})")
    intr = Intrinsics.from_array(data["intrinsics"]) if "intrinsics" in data else None
    meta = json.loads(str(data["meta"])) if "meta" in data else {}
    return Scan(points=data["points"], intrinsics=intr, T_world_camera=data.get("T_world_camera"),
                labels={k: data[k] for k in LABEL_KEYS if k in data}, rgb=data.get("rgb"), meta=meta)


def _pcd_header_size(path: Path) -> tuple[int, int] | None:
    """WIDTH and HEIGHT of a PCD file's header (None when absent)."""
    w = h = None
    with open(path, "rb") as f:
        for _ in range(20):
            line = f.readline().decode("ascii", "replace").split()
            if not line:
                continue
            if line[0] == "WIDTH":
                w = int(line[1])
            elif line[0] == "HEIGHT":
                h = int(line[1])
            elif line[0] == "DATA":
                break
    return (w, h) if w and h else None


def _load_open3d(path: Path) -> Scan:
    o3d = open3d()
    pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False)
    pts = np.asarray(pcd.points, dtype=np.float64)
    if pts.size == 0:
        raise ScanFormatError(f"{path}: Open3D read no points (empty or unsupported file)")
    rgb = (np.asarray(pcd.colors) * 255).round().astype(np.uint8) if pcd.has_colors() else None
    size = _pcd_header_size(path) if path.suffix.lower() == ".pcd" else None
    if size and size[1] > 1 and size[0] * size[1] == len(pts):
        w, h = size
        pts = pts.reshape(h, w, 3)
        rgb = rgb.reshape(h, w, 3) if rgb is not None else None
    return Scan(points=pts, rgb=rgb, meta={"source": str(path)})


def load_scan(path) -> Scan:
    """Read a scan: our ``.npz`` layout, or any PCD/PLY file Open3D reads (organized or not).

    Organized PCD files (``HEIGHT > 1``) keep their image shape; NaN points are kept.

    Raises
    ------
    ScanFormatError
        When the file is missing, corrupt, empty or of an unknown type.

    Examples
    --------
    >>> load_scan("no/such/file.npz")
    Traceback (most recent call last):
    ...
    repro.io.ScanFormatError: no/such/file.npz: no such file
    """
    path = Path(path)
    if not path.is_file():
        raise ScanFormatError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        scan = _load_npz(path)
    elif suffix in (".pcd", ".ply"):
        scan = _load_open3d(path)
    else:
        raise ScanFormatError(f"{path}: unknown scan type {suffix!r}; expected .npz, .pcd or .ply")
    if not scan.valid.any():
        raise ScanFormatError(f"{path}: the scan holds no valid (finite) point")
    return scan
