"""Training scenes of boxes with rounded edges, and the surface network that also learns from them.

Beyond the paper. Chapter 8 finds that the proposed method calls the YCB potted-meat can,
a box whose edges are rounded, a cylinder in a third of its views: where two faces meet
in a rounded edge, the normals turn smoothly, step 1 grows one segment over both faces,
and the network, which has only ever seen boxes with sharp edges, reads the bent segment
as a cylinder's side. The fix belongs in the training data, not in the test meshes
(they stay test-only): this module renders desk scenes of *procedural* rounded boxes
(:func:`rounded_box_mesh`) with the camera, desk and Kinect V2 noise of the training
scenes, labels every pixel from its triangle as chapter 8 labels the YCB boxes (a face's
triangles are rectangles, the rounded band between faces has no surface primitive), and
adds their step-2 segments to chapter 3's training segments
(:func:`train_with_rounded`). A bent segment's truth is its majority surface, a rectangle.

The boxes span the paper's size range and below it (its smallest box is 10 x 5 x 10 cm;
the YCB foam brick and potted-meat can are smaller), their edges rounded with a radius
drawn per box. Nothing here is ever scored on: chapter 8 reports the network on the YCB
meshes and, so that a gain there is not a loss elsewhere, on chapter 6's primitive test
scenes.
"""

from __future__ import annotations

import dataclasses
import math
from io import StringIO

import numpy as np
import pandas as pd

from ..everyday import EverydayConfig, Mesh, mesh_in_own_frame, render_everyday_scan, resting_shape
from ..primitives import ObjectPrimitive
from ..scene import SceneError, place_objects
from .seeds import ROUNDED_TRAIN


@dataclasses.dataclass(frozen=True)
class RoundedConfig:
    """How the rounded-box training scenes are drawn (our choices).

    Attributes
    ----------
    n_scenes : int
        Scenes (seeds of :data:`repro.data.seeds.ROUNDED_TRAIN` from its start).
    n_objects : int
        Objects per scene.
    cylinder_share : float
        Share of the objects that are cylinders with rounded rims (the rest are boxes).
    size_min, size_max : tuple of float
        Edge lengths (metres) drawn uniformly per axis: below the paper's 10 x 5 x 10 cm up
        to its 25 x 20 x 25 cm.
    radius : tuple of float
        Range of the rounding radius (metres), drawn per box and kept under
        ``max_radius_share`` of its shortest edge.
    max_radius_share : float
    lying_share : float
        Share of boxes that lie on a side face (as chapter 8's scenes).
    step : float
        Target triangle size on the flat faces (metres); the rounded band always gets
        ``band_steps`` rows of triangles.
    band_steps : int
    """

    n_scenes: int = 40
    n_objects: int = 8
    cylinder_share: float = 0.5
    size_min: tuple = (0.06, 0.04, 0.05)
    size_max: tuple = (0.25, 0.20, 0.25)
    radius: tuple = (0.003, 0.015)
    max_radius_share: float = 0.3
    lying_share: float = 0.5
    step: float = 0.005
    band_steps: int = 6

    def __post_init__(self) -> None:
        if self.n_scenes < 1 or self.n_objects < 1:
            raise SceneError(f"need at least one scene and one object, got {self.n_scenes} and {self.n_objects}")
        if not 0 <= self.cylinder_share <= 1:
            raise SceneError(f"cylinder_share is a probability, got {self.cylinder_share}")
        lo, hi = np.asarray(self.size_min, float), np.asarray(self.size_max, float)
        if lo.shape != (3,) or hi.shape != (3,) or not (0 < lo).all() or not (lo <= hi).all():
            raise SceneError(f"need 0 < size_min <= size_max (three edges), got {self.size_min} and {self.size_max}")
        if not 0 < self.radius[0] <= self.radius[1]:
            raise SceneError(f"need 0 < radius[0] <= radius[1], got {self.radius}")
        if not 0 < self.max_radius_share < 0.5:
            raise SceneError(f"max_radius_share must lie in (0, 0.5), got {self.max_radius_share}")

    def everyday(self) -> EverydayConfig:
        """Chapter 8's scene settings (camera, desk, noise, label angle) with this config's lying share."""
        return EverydayConfig(n_objects=self.n_objects, cylinder_share=0.0, lying_share=self.lying_share)


def _axis(half: float, inner: float, step: float, band_steps: int) -> np.ndarray:
    """Grid coordinates along one edge of the outer box: ``band_steps`` in each rounded band,
    about ``step`` apart between them."""
    flat = np.linspace(-inner, inner, max(2, int(math.ceil(2 * inner / step)) + 1))
    band = np.linspace(inner, half, band_steps + 1)[1:]
    return np.concatenate([-band[::-1], flat, band])


def rounded_box_mesh(extents, radius: float, step: float = 0.005, band_steps: int = 6):
    """Vertices and triangles of a box of ``extents`` (metres) whose edges and corners are rounded with ``radius``.

    Each face of the outer box is gridded and every grid point moved onto the rounded
    surface: the point of the inner box (the outer one shrunk by ``radius``) nearest to
    it, plus ``radius`` along the way to it. Points over a face's flat part stay where they
    are; those over an edge or a corner land on its quarter cylinder or eighth sphere.
    The triangles face outwards; faces do not share vertices (the mesh is for ray casting).

    Examples
    --------
    >>> v, t = rounded_box_mesh([0.1, 0.06, 0.08], 0.01)
    >>> np.round(v.max(0) - v.min(0), 6).tolist()
    [0.1, 0.06, 0.08]
    >>> bool((np.linalg.norm(np.maximum(np.abs(v) - [0.04, 0.02, 0.03], 0), axis=1) > 0.00999).all())
    True
    """
    half = np.asarray(extents, float) / 2
    if half.shape != (3,) or not (half > 0).all():
        raise SceneError(f"extents must be three positive lengths, got {extents!r}")
    if not 0 < radius < half.min():
        raise SceneError(f"radius must lie in (0, {half.min():g}) for extents {tuple(2 * half)}, got {radius}")
    inner = half - radius
    verts, tris = [], []
    for axis in range(3):
        u, w = [a for a in range(3) if a != axis]
        gu, gw = _axis(half[u], inner[u], step, band_steps), _axis(half[w], inner[w], step, band_steps)
        U, W = np.meshgrid(gu, gw, indexing="ij")
        for sign in (1.0, -1.0):
            c = np.zeros(U.shape + (3,))
            c[..., axis], c[..., u], c[..., w] = sign * half[axis], U, W
            c = c.reshape(-1, 3)
            near = np.clip(c, -inner, inner)
            d = c - near
            v = near + radius * d / np.linalg.norm(d, axis=1, keepdims=True)
            nu, nw = U.shape
            i = np.arange(nu - 1)[:, None] * nw + np.arange(nw - 1)[None, :]
            quads = np.stack([i, i + nw, i + nw + 1, i + 1], -1).reshape(-1, 4)
            t = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]) + sum(len(x) for x in verts)
            verts.append(v)
            tris.append(t)
    v, t = np.concatenate(verts), np.concatenate(tris)
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    inward = np.einsum("ij,ij->i", n, v[t].mean(1)) < 0
    t[inward] = t[inward][:, ::-1]
    area = np.linalg.norm(n, axis=1)
    return v, t[area > 1e-14].astype(np.int64)


def rounded_cylinder_mesh(diameter: float, length: float, radius: float, step: float = 0.005,
                          band_steps: int = 6):
    """Vertices and triangles of a cylinder (axis along z, centred) whose two rims are rounded with ``radius``.

    The profile, a rectangle of half-width ``diameter / 2`` and half-height ``length / 2``
    in the (distance from the axis, z) plane with its two outer corners rounded, is turned
    about the axis in steps of about ``step`` along the circumference.

    Examples
    --------
    >>> v, t = rounded_cylinder_mesh(0.08, 0.12, 0.01)
    >>> np.round(v.max(0) - v.min(0), 3).tolist()      # across x and y: a polygon of 51 sides
    [0.08, 0.08, 0.12]
    """
    R, H = diameter / 2, length / 2
    if not (R > 0 and H > 0):
        raise SceneError(f"diameter and length must be positive, got {diameter} and {length}")
    if not 0 < radius < min(R, H):
        raise SceneError(f"radius must lie in (0, {min(R, H):g}) for this cylinder, got {radius}")
    arc = np.linspace(0, math.pi / 2, band_steps + 1)
    cap = np.linspace(0, R - radius, max(2, int(math.ceil((R - radius) / step)) + 1))
    side = np.linspace(-(H - radius), H - radius, max(2, int(math.ceil(2 * (H - radius) / step)) + 1))
    r = np.concatenate([cap, R - radius + radius * np.sin(arc[1:]), np.full(len(side) - 2, R),
                        R - radius + radius * np.cos(arc[:-1]), cap[::-1]])
    z = np.concatenate([np.full(len(cap), -H), -(H - radius) - radius * np.cos(arc[1:]), side[1:-1],
                        (H - radius) + radius * np.sin(arc[:-1]), np.full(len(cap), H)])
    n_theta = max(24, int(math.ceil(2 * math.pi * R / step)))
    theta = np.linspace(0, 2 * math.pi, n_theta, endpoint=False)
    v = np.stack([np.outer(r, np.cos(theta)), np.outer(r, np.sin(theta)), np.repeat(z[:, None], n_theta, 1)], -1)
    v = v.reshape(-1, 3)
    i = np.arange(len(r) - 1)[:, None] * n_theta + np.arange(n_theta)[None, :]
    j = np.arange(len(r) - 1)[:, None] * n_theta + (np.arange(n_theta)[None, :] + 1) % n_theta
    quads = np.stack([i, i + n_theta, j + n_theta, j], -1).reshape(-1, 4)
    t = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    area = np.linalg.norm(n, axis=1)
    t = t[area > 1e-14]
    n = n[area > 1e-14]
    inward = np.einsum("ij,ij->i", n, v[t].mean(1)) < 0
    t[inward] = t[inward][:, ::-1]
    return v, t.astype(np.int64)


def sample_rounded_box(rng: np.random.Generator, cfg: RoundedConfig = RoundedConfig()) -> Mesh:
    """One rounded box with random edges and radius (:class:`RoundedConfig`), labelled as chapter 8's boxes."""
    e = rng.uniform(cfg.size_min, cfg.size_max)
    r = min(rng.uniform(*cfg.radius), cfg.max_radius_share * e.min())
    v, t = rounded_box_mesh(e, r, cfg.step, cfg.band_steps)
    return mesh_in_own_frame(f"rounded box r={1e3 * r:.1f} mm", ObjectPrimitive.HEXAHEDRON, v, t,
                             angle=cfg.everyday().label_angle)


def sample_rounded_cylinder(rng: np.random.Generator, cfg: RoundedConfig = RoundedConfig()) -> Mesh:
    """One cylinder with rounded rims: diameter and length from the box edges' range, labelled as chapter 8's cans."""
    lo, hi = np.asarray(cfg.size_min, float), np.asarray(cfg.size_max, float)
    dia = rng.uniform(lo[1], min(hi[0], hi[2]))
    length = rng.uniform(lo.min(), hi.max())
    r = min(rng.uniform(*cfg.radius), cfg.max_radius_share * min(dia, length))
    v, t = rounded_cylinder_mesh(dia, length, r, cfg.step, cfg.band_steps)
    return mesh_in_own_frame(f"rounded cylinder r={1e3 * r:.1f} mm", ObjectPrimitive.CYLINDER, v, t,
                             angle=cfg.everyday().label_angle)


ROUNDED_STREAM = 11
"""Random stream of the rounded-box scenes: scene ``s`` draws from ``[11, s]``, apart from every other scene."""


def simulate_rounded(seed: int, cfg: RoundedConfig = RoundedConfig()):
    """One desk scan of ``cfg.n_objects`` rounded boxes and cylinders from one seed, labelled per pixel.

    Examples
    --------
    >>> scan = simulate_rounded(0, RoundedConfig(n_objects=2, cylinder_share=0.0))
    >>> scan.points.shape, [o["primitive"] for o in scan.meta["objects"]]
    ((424, 512, 3), ['hexahedron', 'hexahedron'])
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng([ROUNDED_STREAM, int(seed)])
    ecfg = cfg.everyday()
    meshes: list[Mesh] = []

    def shapes(rng):
        meshes[:] = [sample_rounded_cylinder(rng, cfg) if rng.random() < cfg.cylinder_share
                     else sample_rounded_box(rng, cfg) for _ in range(cfg.n_objects)]
        return [resting_shape(m, ecfg) for m in meshes]

    spec = place_objects(rng, ecfg.scene, shapes)
    scan = render_everyday_scan(spec, list(meshes), ecfg, rng)
    scan.meta.update(seed=int(seed), source="rounded boxes and cylinders (repro.data.rounded)")
    return scan


def segments_key(cfg: RoundedConfig, data) -> "cache.Key":
    """Cache key of the labelled segments of the rounded-box scenes (stage ``"rounded-segments"``)."""
    from .. import cache

    return cache.key("rounded-segments", {"rounded": dataclasses.asdict(cfg), "min_points": data.min_points,
                                          "segmentation": dataclasses.asdict(data.segmentation),
                                          "voxel": dataclasses.asdict(data.voxel)})


def rounded_segments(cfg: RoundedConfig = RoundedConfig(), data=None, progress: bool = True):
    """Voxel grids, labels and a per-segment table of the rounded-box scenes' labelled segments (cached).

    Every step-2 segment of at least ``data.min_points`` points whose majority truth is a
    surface primitive, as :func:`repro.data.segments.build_split` keeps them; ``data`` is a
    :class:`repro.data.segments.DataConfig` (segmentation, voxel grid, minimum size).
    """
    from .. import cache
    from ..progress import bar
    from .segments import DataConfig, labelled_segment_arrays

    data = data or DataConfig()

    def make():
        seeds = bar(ROUNDED_TRAIN.seeds(cfg.n_scenes), desc="rounded-shape segments", enabled=progress,
                    mininterval=5.0)
        return labelled_segment_arrays(((s, simulate_rounded(s, cfg)) for s in seeds), data)

    z = cache.load_or_make(segments_key(cfg, data), make, cache.save_arrays, cache.load_arrays)
    return z["grids"], z["labels"], pd.read_json(StringIO(str(z["table"])))


def network_key(cfg: RoundedConfig, data, train_cfg) -> "cache.Key":
    """Cache key of the network :func:`train_with_rounded` makes (stage ``"rounded-surface-network"``)."""
    from .. import cache, network
    from .segments import split_key, train_seed_list, val_seed_list

    return cache.key("rounded-surface-network", {"train": network.resolved_config(train_cfg)},
                     [split_key(train_seed_list(data), data), split_key(val_seed_list(data), data),
                      segments_key(cfg, data)])


def train_with_rounded(data=None, train_cfg=None, cfg: RoundedConfig = RoundedConfig(), progress: bool = True):
    """The surface network that learnt from chapter 3's training segments and the rounded boxes' (cached).

    Chapter 3's recipe (``train_cfg``, its validation split scored after every epoch), the
    training set grown by :func:`rounded_segments`. Returns the network; its ``meta`` holds
    the history and the number of segments of each kind.
    """
    from .. import cache, network
    from .segments import DataConfig, build_split, train_seed_list, val_seed_list

    data = data or DataConfig()
    train_cfg = train_cfg or network.TrainConfig()
    k = network_key(cfg, data, train_cfg)

    def make():
        gs, ys, _ = build_split(train_seed_list(data), data, progress)
        gr, yr, _ = rounded_segments(cfg, data, progress)
        vg, vy, _ = build_split(val_seed_list(data), data, progress)
        net, history = network.train(np.concatenate([gs, gr]), np.concatenate([ys, yr]), train_cfg,
                                     val=(vg, vy) if len(vg) else None, progress=progress)
        net.meta = {"history": history, "training_set": "simulated + rounded shapes",
                    "train": network.resolved_config(train_cfg), "n_train_segments": int(len(gs) + len(gr)),
                    "n_rounded_segments": int(len(gr))}
        return net

    net = cache.load_or_make(k, make, lambda n, tmp: network.save(n, tmp, n.meta), network.load, suffix=".pt")
    net.meta["cache_key"] = [k.stage, k.digest]
    return net
