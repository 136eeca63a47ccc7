"""A user's own mesh file: loaded with clear checks, put on the desk, scanned and grasped.

``repro simulate --mesh FILE`` and ``repro grasp --mesh FILE`` come here. A mesh is
put in its own frame as the YCB meshes of :mod:`repro.everyday` are (centred on its
bounding box, a box-like one turned onto the axes) and, when the user names its object
primitive, every triangle is labelled from its normal, so the scans it gives are scored
like any other. Anything that would make a silent wrong scan (millimetres, an empty or
flat mesh, one wider than the desk) is refused with one line naming the problem.
"""

from __future__ import annotations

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
    from pathlib import Path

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
