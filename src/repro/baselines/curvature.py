"""The curvature baseline of the paper's Figure 8 (its reference [6]): object primitive from curvature.

The idea of [6]: the three object primitives differ in how round their surfaces are. A
box is flat almost everywhere, a cylinder is curved in one direction, a sphere in two.
For every object point we estimate two curvatures from the organized grid, the change of
the normal per metre along the image row and along the image column
(``|n(u+s) - n(u-s)| / |p(u+s) - p(u-s)|``, s = 5 pixels, and likewise for ``v``); their larger and
smaller values are proxies for the principal curvatures. An object is described by the
medians of both over its points, and classified by the nearest class centre in
log-curvature space, the centres being learnt on training scenes (:func:`fit`).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..eval.matching import majority_truth
from ..primitives import ObjectPrimitive
from ..segmentation import SegmentationConfig, SegmentationWarning, segment


def point_curvatures(points: np.ndarray, normals: np.ndarray, mask: np.ndarray, step: int = 5):
    """``(k_max, k_min)`` per pixel of an organized cloud (NaN outside ``mask`` or near its border), 1/m.

    Differences are taken ``step`` pixels to either side: over one pixel the normals'
    noise (a few degrees) would swamp the curvature of anything but a small sphere.
    """
    p = np.where(mask[..., None], points, np.nan).astype(np.float64)
    n = np.where(mask[..., None], normals, np.nan).astype(np.float64)
    k = []
    for axis in (0, 1):
        sl_a = [slice(None)] * 2
        sl_b = [slice(None)] * 2
        sl_a[axis], sl_b[axis] = slice(2 * step, None), slice(None, -2 * step)
        dn = np.linalg.norm(n[tuple(sl_a)] - n[tuple(sl_b)], axis=-1)
        dp = np.linalg.norm(p[tuple(sl_a)] - p[tuple(sl_b)], axis=-1)
        c = np.full(mask.shape, np.nan)
        centre = [slice(None)] * 2
        centre[axis] = slice(step, -step)
        with np.errstate(invalid="ignore", divide="ignore"):
            c[tuple(centre)] = dn / dp
        k.append(c)
    return np.fmax(k[0], k[1]), np.fmin(k[0], k[1])


def object_features(scan, seg) -> tuple[np.ndarray, np.ndarray]:
    """``(labels, features)``: per found object, log10 of the median ``k_max`` and ``k_min`` (+1e-3)."""
    kmax, kmin = point_curvatures(scan.points, seg.normals, seg.object_label >= 0)
    labels, feats = [], []
    for o in range(seg.n_objects):
        m = (seg.object_label == o) & np.isfinite(kmax) & np.isfinite(kmin)
        if m.sum() < 10:
            continue
        labels.append(o)
        feats.append([np.log10(np.median(kmax[m]) + 1e-3), np.log10(np.median(kmin[m]) + 1e-3)])
    return np.array(labels, int), np.array(feats, float).reshape(-1, 2)


@dataclasses.dataclass(frozen=True)
class CurvatureClassifier:
    """Nearest class centre (per-feature standardized) in log-curvature space."""

    centres: np.ndarray      # (3, 2), rows in ObjectPrimitive order
    scale: np.ndarray        # (2,)

    def predict(self, features: np.ndarray) -> np.ndarray:
        """Object primitive index per feature row."""
        d = ((features[:, None, :] - self.centres[None]) / self.scale) ** 2
        return d.sum(-1).argmin(1)


def scan_features(scan, seg_cfg: SegmentationConfig = SegmentationConfig()):
    """Features and true primitives of the estimated objects of one scan that have one."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SegmentationWarning)
        seg = segment(scan, seg_cfg)
    labels, f = object_features(scan, seg)
    t = majority_truth(scan.labels["object_primitive"], seg.object_label, labels)
    keep = t >= 0
    return f[keep], t[keep]


def training_features(scans, seg_cfg: SegmentationConfig = SegmentationConfig()):
    """Features and true primitives of every object in ``scans`` (training scenes)."""
    X, y = zip(*(scan_features(scan, seg_cfg) for scan in scans))
    return np.concatenate(X), np.concatenate(y)


def training_features_cached(seeds, seg_cfg: SegmentationConfig = SegmentationConfig(), scene=None,
                             progress: bool = True):
    """:func:`training_features` of the training scenes ``seeds``, cached under ``build/``.

    Stage ``"curvature-features"`` of :mod:`repro.cache`, keyed by the seeds, the
    segmentation settings and the scans' key. (Chapters 6 and 8 both fit the curvature
    baseline on the same 300 training scenes.)
    """
    import functools

    from .. import cache
    from ..data.scans import map_scans, scans_key
    from ..scene import SceneConfig

    scene = scene or SceneConfig()
    seeds = [int(s) for s in seeds]
    k = cache.key("curvature-features", {"seeds": seeds, "segmentation": dataclasses.asdict(seg_cfg)},
                  [scans_key(scene)])

    def make():
        X, y = zip(*map_scans(functools.partial(scan_features, seg_cfg=seg_cfg), seeds, scene,
                              progress=progress, desc="curvature features"))
        return {"X": np.concatenate(X), "y": np.concatenate(y)}

    z = cache.load_or_make(k, make, cache.save_arrays, cache.load_arrays)
    return z["X"], z["y"]


def fit(X: np.ndarray, y: np.ndarray) -> CurvatureClassifier:
    """Class centres (medians) and feature scales from training objects."""
    centres = np.stack([np.median(X[y == c], axis=0) for c in range(3)])
    scale = X.std(axis=0) + 1e-6
    return CurvatureClassifier(centres, scale)


def classify(scan, seg, clf: CurvatureClassifier) -> dict:
    """``{object label: ObjectPrimitive}`` for the objects of one segmented scan."""
    labels, f = object_features(scan, seg)
    return {int(o): ObjectPrimitive(int(p)) for o, p in zip(labels, clf.predict(f))} if len(labels) else {}
