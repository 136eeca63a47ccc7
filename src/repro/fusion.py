"""Object primitive from surface likelihoods (the paper's Sec. 2.2 and 3.1, Figure 1).

Every segment of an object carries a likelihood vector over the four surface primitives
(the network's softmax). The paper integrates the likelihoods of an object's segments per
surface primitive, takes the surface primitive of maximum integrated likelihood and maps
it through Figure 1 to the object primitive. The paper does not say how it integrates;
:func:`integrate` offers the candidates the book compares:

``"weighted_sum"`` (default)
    sum over segments of (points in the segment) x (likelihood): large, well-seen
    surfaces count most.
``"sum"``
    plain sum of the likelihoods: every segment one vote, however small.
``"weighted_log"``
    point-weighted sum of log-likelihoods (a naive-Bayes product): one confident
    "no" from any segment can veto a primitive.
``"max"``
    the largest single likelihood of each primitive over the segments.
"""

from __future__ import annotations

import numpy as np

from .primitives import OBJECT_OF_SURFACE, ObjectPrimitive, SurfacePrimitive

METHODS = ("weighted_sum", "sum", "weighted_log", "max")
"""Names of the integration rules :func:`integrate` knows."""

DESCRIPTIONS = {"weighted_sum": "point-weighted sum (our default)", "sum": "plain sum",
                "weighted_log": "point-weighted sum of log-likelihoods", "max": "largest single likelihood"}
"""Each rule of :data:`METHODS` in words, as tables show it."""


def integrate(likelihoods: np.ndarray, points: np.ndarray | None = None, method: str = "weighted_sum") -> np.ndarray:
    """Integrated score per surface primitive (length 4) of one object's segments.

    Parameters
    ----------
    likelihoods : (S, 4) softmax likelihoods of the object's S segments.
    points : (S,) points per segment (weights of the weighted rules).
    method : one of :data:`METHODS`.

    Examples
    --------
    >>> integrate(np.array([[0.9, 0.1, 0, 0], [0.2, 0.8, 0, 0]]), np.array([100, 300]))
    array([150., 250.,   0.,   0.])
    """
    L = np.atleast_2d(np.asarray(likelihoods, np.float64))
    if L.shape[1] != 4 or len(L) == 0:
        raise ValueError(f"likelihoods must be (S, 4) with S >= 1, got {L.shape}")
    w = np.ones(len(L)) if points is None else np.asarray(points, np.float64)
    if method == "weighted_sum":
        return w @ L
    if method == "sum":
        return L.sum(0)
    if method == "weighted_log":
        return w @ np.log(np.clip(L, 1e-6, 1.0))
    if method == "max":
        return L.max(0)
    raise ValueError(f"unknown integration method {method!r}; expected one of {METHODS}")


def object_primitive(likelihoods: np.ndarray, points: np.ndarray | None = None, method: str = "weighted_sum"):
    """Object primitive by the maximum integrated surface likelihood and Figure 1.

    Returns
    -------
    primitive : ObjectPrimitive
    surface : SurfacePrimitive that won
    scores : (4,) integrated scores
    """
    scores = integrate(likelihoods, points, method)
    surface = SurfacePrimitive(int(np.argmax(scores)))
    return OBJECT_OF_SURFACE[surface], surface, scores


def object_likelihoods(likelihoods: np.ndarray, points: np.ndarray | None = None) -> dict:
    """Point-weighted mean likelihood of each object primitive (Figure 1 groups summed), for reports."""
    L = np.atleast_2d(np.asarray(likelihoods, np.float64))
    w = np.ones(len(L)) if points is None else np.asarray(points, np.float64)
    mean = (w @ L) / max(w.sum(), 1e-12)
    out = {o.label: 0.0 for o in ObjectPrimitive}
    for s, o in OBJECT_OF_SURFACE.items():
        out[o.label] += float(mean[s])
    return out


def majority(proposed: str, *others: str) -> str:
    """The object primitive most of the answers name, counting ``""`` (no answer) as no vote; where no name has
    two votes, ``proposed``'s answer.

    Not in the paper, and not a likelihood rule: chapters 8 and 9 let the proposed method,
    end-to-end 3D ShapeNets and the superquadric peer vote on each object, so that where
    two of three are right they outvote the third, with nothing to tune.

    Examples
    --------
    >>> majority("cylinder", "hexahedron", "hexahedron")
    'hexahedron'
    >>> majority("sphere", "cylinder", "hexahedron")
    'sphere'
    >>> majority("", "cylinder", "cylinder")
    'cylinder'
    """
    votes = [a for a in (proposed, *others) if a]
    best = max(set(votes), key=votes.count, default="")
    return best if votes.count(best) >= 2 else proposed
