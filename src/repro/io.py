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
from pathlib import Path

import numpy as np

from .cache import write_atomic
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


def read_mesh(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(V, 3)`` float64 and triangles ``(T, 3)`` int64 of a mesh file (OBJ, PLY,
    STL, OFF, glTF: whatever Open3D reads); empty arrays where it holds no mesh.

    Open3D's legacy reader skips an OBJ's faces of more than three corners (the YCB chips
    can and strawberry hulls are made of quads), so such a file is read with Open3D's
    tensor reader, which triangulates them.
    """
    o3d = open3d()
    path = Path(path)
    with quiet_c_output():          # an OBJ may name a material file that is not there
        if path.suffix.lower() == ".obj" and _obj_has_polygons(path):
            tm = o3d.t.io.read_triangle_mesh(str(path))
            if "indices" not in tm.triangle:
                return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
            v, t = tm.vertex.positions.numpy(), tm.triangle.indices.numpy()
        else:
            m = o3d.io.read_triangle_mesh(str(path))
            v, t = np.asarray(m.vertices), np.asarray(m.triangles)
    return v.astype(np.float64).reshape(-1, 3), t.astype(np.int64).reshape(-1, 3)


def _obj_has_polygons(path: Path) -> bool:
    """Whether an OBJ file holds a face with more than three corners."""
    with open(path, "rb") as f:
        return any(line.startswith(b"f ") and len(line.split()) > 4 for line in f)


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

    write_atomic(path, write)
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


_PLY_TYPES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
              "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4, "double": 8, "float64": 8}


def _read_header(path: Path, end: bytes, max_lines: int = 200) -> tuple[list[list[str]], int]:
    """Header lines (split into words) up to and including the line starting with ``end``, and its byte size."""
    lines, size = [], 0
    with open(path, "rb") as f:
        for _ in range(max_lines):
            raw = f.readline()
            if not raw:
                break
            size += len(raw)
            words = raw.decode("ascii", "replace").split()
            lines.append(words)
            if words and words[0].encode() == end:
                return lines, size
    raise ScanFormatError(f"{path}: no complete {path.suffix.upper()[1:]} header (no {end.decode()!r} line)")


def _pcd_layout(path: Path) -> dict:
    """WIDTH, HEIGHT, POINTS, DATA kind, bytes per point and header size of a PCD file."""
    lines, header = _read_header(path, b"DATA")
    h = {w[0]: w[1:] for w in lines if w and not w[0].startswith("#")}
    try:
        width, height = int(h.get("WIDTH", ["0"])[0]), int(h.get("HEIGHT", ["1"])[0])
        points = int(h.get("POINTS", [str(width * height)])[0])
        row = sum(int(s) * int(c) for s, c in zip(h["SIZE"], h.get("COUNT", ["1"] * len(h["SIZE"]))))
    except (KeyError, ValueError, IndexError) as e:
        raise ScanFormatError(f"{path}: malformed PCD header ({type(e).__name__}: {e})") from e
    return {"width": width, "height": height, "points": points, "data": h["DATA"][0], "row": row, "header": header}


def _ply_layout(path: Path) -> dict:
    """Vertex count, format, bytes per vertex (binary) and header size of a PLY file."""
    lines, header = _read_header(path, b"end_header")
    if not lines or lines[0] != ["ply"]:
        raise ScanFormatError(f"{path}: not a PLY file (no 'ply' magic line)")
    fmt, n, row, first, element = None, None, 0, None, None
    for w in lines[1:]:
        if w[:1] == ["format"]:
            fmt = w[1]
        elif w[:1] == ["element"]:
            element = w[1]
            first = first or element
            if element == "vertex":
                n = int(w[2])
        elif w[:1] == ["property"] and element == "vertex":
            if w[1] == "list":
                row = None                  # variable length: no size check
            elif row is not None:
                row += _PLY_TYPES.get(w[1], 0)
    if n is None:
        raise ScanFormatError(f"{path}: the PLY header declares no vertex element")
    return {"points": n, "format": fmt, "row": row if first == "vertex" else None, "header": header}


def _check_lines(path: Path, lay: dict) -> int:
    """An ASCII file's point count, after checking it has a data line for each declared point."""
    with open(path, "rb") as f:
        f.seek(lay["header"])
        have = sum(1 for line in f if line.strip())
    if have < lay["points"]:
        raise ScanFormatError(f"{path}: truncated: the header declares {lay['points']} points, "
                              f"the file holds {have} data lines")
    return lay["points"]


def _check_complete(path: Path) -> int:
    """The point count a PCD or PLY header declares, after checking the file holds that much data.

    Raises
    ------
    ScanFormatError
        ``truncated`` when the header promises more data than the file holds.
    """
    size = path.stat().st_size
    if path.suffix.lower() == ".pcd":
        lay = _pcd_layout(path)
        have = size - lay["header"]
        if lay["data"] == "binary":
            need = lay["points"] * lay["row"]
        elif lay["data"] == "binary_compressed":
            with open(path, "rb") as f:
                f.seek(lay["header"])
                sizes = np.frombuffer(f.read(8), np.uint32)
            need = 8 + int(sizes[0]) if len(sizes) == 2 else 8
        else:                                   # ascii: one line a point
            return _check_lines(path, lay)
    else:
        lay = _ply_layout(path)
        have = size - lay["header"]
        if lay["format"] == "ascii":
            return _check_lines(path, lay)
        need = lay["points"] * lay["row"] if lay["row"] else 0
    if have < need:
        raise ScanFormatError(f"{path}: truncated: the header declares {lay['points']} points ({need} bytes), "
                              f"the file holds {max(have, 0)} bytes of data")
    return lay["points"]


def _load_open3d(path: Path) -> Scan:
    o3d = open3d()
    declared = _check_complete(path)
    with quiet_c_output():                      # Open3D prints its own warnings; we raise ours
        pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False)
    pts = np.asarray(pcd.points, dtype=np.float64)
    if pts.size == 0:
        raise ScanFormatError(f"{path}: Open3D read no points (empty or unsupported file)")
    if len(pts) != declared:
        raise ScanFormatError(f"{path}: truncated or damaged: the header declares {declared} points, "
                              f"{len(pts)} could be read")
    rgb = (np.asarray(pcd.colors) * 255).round().astype(np.uint8) if pcd.has_colors() else None
    if path.suffix.lower() == ".pcd":
        lay = _pcd_layout(path)
        w, h = lay["width"], lay["height"]
        if h > 1 and w * h == len(pts):
            pts = pts.reshape(h, w, 3)
            rgb = rgb.reshape(h, w, 3) if rgb is not None else None
    return Scan(points=pts, rgb=rgb, meta={"source": str(path)})


MAX_RANGE_M = 50.0
"""Points further than this from the camera (metres) mean a scan in other units."""


def units_problem(points: np.ndarray, rows: np.ndarray | None = None) -> str | None:
    """A one-line diagnosis when ``points`` cannot be in metres (``None`` when they can).

    Depth sensors for table tops see a few metres at most; a scan whose typical point
    lies hundreds of units away was written in millimetres (or centimetres).

    Examples
    --------
    >>> units_problem(np.array([[0.1, 0.0, 0.9], [0.0, 0.1, 1.1]]))
    >>> print(units_problem(np.array([[100.0, 0.0, 900.0], [0.0, 100.0, 1100.0]])))
    points lie 906 units from the camera (median): is the scan in millimetres? repro expects metres (divide the coordinates by 1000)
    """
    p = np.asarray(points).reshape(-1, 3)
    p = p[::17] if rows is None else p[rows[::17]]        # a sample is plenty (rows: the points to use)
    p = np.asarray(p[np.isfinite(p).all(axis=1)], np.float64)
    if not len(p):
        return None
    r = float(np.median(np.linalg.norm(p, axis=1)))
    if r > MAX_RANGE_M:
        return (f"points lie {r:.0f} units from the camera (median): is the scan in millimetres? "
                "repro expects metres (divide the coordinates by 1000)")
    return None


def load_scan(path) -> Scan:
    """Read a scan: our ``.npz`` layout, or any PCD/PLY file Open3D reads (organized or not).

    Organized PCD files (``HEIGHT > 1``) keep their image shape; NaN points are kept.

    Raises
    ------
    ScanFormatError
        When the file is missing, corrupt, truncated, empty, of an unknown type, or
        evidently not in metres.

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
    problem = units_problem(scan.points)
    if problem:
        raise ScanFormatError(f"{path}: {problem}")
    return scan
