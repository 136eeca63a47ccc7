"""A user's own mesh file: loaded with clear checks, put on the desk, scanned and grasped.

``repro simulate --mesh FILE`` and ``repro grasp --mesh FILE`` come here. A mesh is
put in its own frame as the YCB meshes of :mod:`repro.everyday` are (centred on its
bounding box, a box-like one turned onto the axes) and, when the user names its object
primitive, every triangle is labelled from its normal, so the scans it gives are scored
like any other. Anything that would make a silent wrong scan (millimetres, an empty or
flat mesh, one wider than the desk) is refused with one line naming the problem.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .everyday import (EverydayConfig, Mesh, MeshError, mesh_in_own_frame, render_everyday_scan, resting_shape,
                       triangle_normals)
from .io import Scan, read_mesh
from .primitives import ObjectPrimitive
from .scene import SceneConfig, SceneError, place_objects

MESH_SUFFIXES = (".obj", ".stl")
"""Mesh files a user may give: what Open3D reads and pybullet collides alike."""

LARGEST_MESH = 3.0
"""Metres: a mesh whose bounding box is longer than this is taken for one in millimetres."""


def load_mesh_file(path, primitive: ObjectPrimitive | str | None = None, scale: float = 1.0,
                   collision=None, angle: float = 25.0, desk_half_size: float = SceneConfig().desk_half_size) -> Mesh:
    """A user's mesh file (OBJ or STL, metres), put in its own frame as :func:`load_mesh` does.

    Parameters
    ----------
    path : the visual mesh (rays are cast against it).
    primitive : the object primitive it is scored against (labels every triangle as
        :func:`load_mesh` does for the YCB meshes), or None: unlabelled, any grasp counts.
    scale : factor on the file's coordinates (0.001 for a file in millimetres).
    collision : optional collision mesh in the same file frame (e.g. a V-HACD
        decomposition); default: the visual mesh.

    Raises
    ------
    MeshError
        A missing file, a file that is not a mesh, an empty or flat mesh, a mesh in
        millimetres (longer than :data:`LARGEST_MESH` metres after ``scale``) or one too
        wide to stand on the desk. One line each, naming the problem.

    Examples
    --------
    >>> from repro.everyday import mesh_file
    >>> m = load_mesh_file(mesh_file("YcbFoamBrick"), "hexahedron")
    >>> m.primitive.label, [round(float(e), 3) for e in m.extents]
    ('hexahedron', [0.054, 0.078, 0.054])
    """

    if isinstance(primitive, str):
        names = {o.label: o for o in ObjectPrimitive}
        if primitive not in names:
            raise MeshError(f"unknown object primitive {primitive!r}; known: {', '.join(names)}")
        primitive = names[primitive]
    if not 0 < scale <= 1000:
        raise MeshError(f"scale must be positive (and at most 1000), got {scale}")
    files = [Path(path)] + ([Path(collision)] if collision else [])
    for f in files:
        if f.suffix.lower() not in MESH_SUFFIXES:
            raise MeshError(f"{f}: not a mesh file this method reads (use {' or '.join(MESH_SUFFIXES)})")
        if not f.is_file():
            raise MeshError(f"{f}: no such file")
    v, t = read_mesh(files[0])
    if len(v) < 4 or len(t) < 4:
        raise MeshError(f"{files[0]}: no mesh in it ({len(v)} vertices, {len(t)} triangles; not a mesh, or empty)")
    if not np.isfinite(v).all():
        raise MeshError(f"{files[0]}: vertices that are not finite numbers")
    extents = scale * (v.max(0) - v.min(0))
    if extents.max() > LARGEST_MESH:
        raise MeshError(f"{files[0]}: {extents.max():.1f} m long after scale {scale:g}: a mesh in millimetres? "
                        f"give --scale 0.001 (the method works in metres)")
    if extents.min() < 1e-3 or triangle_normals(v, t)[1].sum() * scale ** 2 < 1e-6:
        raise MeshError(f"{files[0]}: a degenerate mesh (extents {np.round(extents, 4).tolist()} m, "
                        f"no surface to see)")
    if np.sort(extents)[1] > desk_half_size:
        raise MeshError(f"{files[0]}: {np.sort(extents)[1]:.2f} m across: wider than the desk can hold "
                        f"(objects stand within {desk_half_size:g} m of its centre)")
    return mesh_in_own_frame(files[0].stem, primitive, v, t, scale, angle, source=str(files[0].resolve()),
                             collision=str(files[-1].resolve()) if collision else "")


def simulate_mesh(seed: int, mesh: Mesh, copies: int = 1, cfg: EverydayConfig = EverydayConfig()) -> Scan:
    """A desk scan of ``copies`` copies of ``mesh``, each in a random resting pose (as in
    chapter 8's scenes: a random yaw, lying on a side with ``cfg.lying_share``), labelled
    per pixel when the mesh has a primitive.

    Raises
    ------
    SceneError
        The copies could not be placed on the desk within the image.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(copies, bool) or not isinstance(copies, (int, np.integer)) or not 1 <= copies <= 20:
        raise SceneError(f"copies must be an integer from 1 to 20, got {copies!r}")
    rng = np.random.default_rng([USER_MESH_STREAM, int(seed)])
    shape = resting_shape(mesh, cfg)
    spec = place_objects(rng, cfg.scene, lambda rng: [shape] * int(copies))
    scan = render_everyday_scan(spec, [mesh] * int(copies), cfg, rng)
    scan.meta.update(seed=int(seed), source=f"user mesh {mesh.source}")
    return scan


USER_MESH_STREAM = 7
"""Random stream of a user's mesh: scans and grasp trials draw from ``[7, seed]`` (the YCB
meshes' trials from ``[seed, 100 + index]``), apart from every other scene."""


DEVELOPMENT_MESHES = {
    # (length x, width y, height z, centre x, centre y, yaw in degrees) of each box, bottoms at z = 0
    "handled block": ((0.18, 0.06, 0.06, 0.0, 0.0, 0.0),          # a body with a grip and a foot under it
                      (0.045, 0.11, 0.05, 0.02, -0.085, 0.0),
                      (0.09, 0.07, 0.06, 0.02, -0.175, 0.0)),
    "bent bar": ((0.075, 0.035, 0.035, -0.0727, 0.0128, 20.0),    # three 3.5 cm bars at 20-degree bends
                 (0.075, 0.035, 0.035, 0.0, 0.0, 0.0),
                 (0.075, 0.035, 0.035, 0.0727, 0.0128, -20.0)),
}
"""Objects no primitive fits, made of boxes, on which chapter 8 develops its grasp additions
(the YCB meshes stay test-only): a block with a grip too long for the hand whichever way
its box is taken (as a power drill lying on its side), and a low bent bar (as a banana)."""


def box_union_obj(parts, path) -> Path:
    """Write the boxes ``parts`` (rows as in :data:`DEVELOPMENT_MESHES`) as one OBJ file,
    one object per box, so that pybullet collides each box's convex hull; returns the path."""

    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (0.0, 1.0)])
    faces = np.array([(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
                      (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)])
    c = corners[faces]
    inward = np.einsum("ij,ij->i", np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]), c.mean(1) - [0, 0, 0.5]) < 0
    faces[inward] = faces[inward][:, ::-1]                 # every triangle counter-clockwise seen from outside
    lines = []
    for k, (sx, sy, sz, cx, cy, yaw) in enumerate(parts):
        a = np.radians(yaw)
        R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
        v = (corners * [sx, sy, sz]) @ R.T + [cx, cy, 0.0]
        lines.append(f"o part{k}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in v]
        lines += [f"f {8 * k + i + 1} {8 * k + j + 1} {8 * k + m + 1}" for i, j, m in faces]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def development_mesh(name: str, folder=None) -> Mesh:
    """One of :data:`DEVELOPMENT_MESHES` as a :class:`~repro.everyday.Mesh` without a primitive
    (its OBJ written under ``folder``, default ``build/development-meshes``)."""
    from . import paths

    if name not in DEVELOPMENT_MESHES:
        raise MeshError(f"unknown development mesh {name!r}; known: {', '.join(DEVELOPMENT_MESHES)}")
    folder = paths.build_dir() / "development-meshes" if folder is None else folder
    f = box_union_obj(DEVELOPMENT_MESHES[name], Path(folder) / f"{name.replace(' ', '_')}.obj")
    return load_mesh_file(f, None, collision=f)
