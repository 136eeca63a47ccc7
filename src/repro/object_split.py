"""The object split that survives contact: surface pieces joined across convex or smooth connections.

Euclidean clustering (:mod:`repro.segmentation`, step 3) separates only objects with a
gap between them. Objects that touch, stand on or lean against one another meet along
*concave* edges, while the faces of one object meet along convex ones (a box's top and
side) or continue smoothly (a cylinder's side). So, after the paper's step 1 has cut the
objects into surface pieces, :func:`convex_groups` joins two adjacent pieces when the
connection between them is convex or smooth, and the objects are the connected groups
(the local-convexity idea of Stein et al. 2014, "Object partitioning using local
convexity", LCCP, with the paper's step-1 segments in place of supervoxels).

The convexity of a connection is measured *locally*, where the two pieces meet: within
``radius`` of the middle of their shared boundary, each piece's points give a centroid
``c`` and a mean normal ``n`` (normals point towards the camera, i.e. out of the
object). The connection is convex when ``(n_a - n_b) . (c_a - c_b) > 0`` (the normals
open away from each other) and smooth when the normals differ by less than
``smooth_angle`` and the pieces continue each other (no step along the normal); a sharp
concave connection (box on box: about 90 degrees) and a step cut. A
gently concave one (the inside of a bowl or a mug) stays joined: chosen on the mOSD
learn split, where 45 degrees keeps bowls and mugs whole and still cuts stacked boxes.

**Stacks** (:func:`stacked_groups`, the split ``"convexity+stacks"``). Where a box stands
on a box, the paper's step 1 often grows one piece over both: their fronts (or sides)
nearly continue each other, and at the seam the depth step and the change of normal are
no larger than the noise of a flat face. Such a piece cannot be cut by judging
connections between pieces. But a stack leaves a trace the judgment does see: a concave
connection, inside one group, between a face that looks up (the lower box's top) and a
piece that rises above it (the upper box). That face's height is the contact height, so
every piece of the group with enough points both above and below it is cut there, and
the group's pieces are joined again, never across the contact (the constrained cuts of
Schoeler et al. 2015, "Constrained planar cuts", with the cut plane taken as the
supporting face instead of fitted to the concave edges). Two faces that both look up, one
higher than the other by more than the margin (the upper box's top beside the lower box's,
where the normals at the occlusion edge between them are too ragged to judge), are never
joined directly, and the lower one is a contact too. And where only a thin strip of the
lower box's top shows, step 1 often grows one piece over both boxes' fronts, so the strip
meets that piece twice: convexly at its front edge (its own box's front) and concavely at
its back edge (the upper box's front), and the connection, judged as a whole, looks convex.
The back edge still shows, pixel by pixel: there the wall's point of each boundary pair
lies above the strip's. A face that looks up is a contact too where a wall (a piece whose
normals are within ``face_angle`` of horizontal) rises from it along enough boundary pairs,
steeply (the wall's points there have near-horizontal normals: a sphere's side above its
cap rises too, but slopes), and reaches well above it (an object's own rim rises, by noise,
only millimetres).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def piece_connections(labels: np.ndarray, edges: np.ndarray, min_pairs: int = 4):
    """Adjacent pieces: ``(a, b, pairs, first)`` for every pair ``a < b`` sharing at least ``min_pairs`` edges.

    ``first`` is, per connection, the boundary edges' indices into ``edges`` (a list of arrays).
    """
    la, lb = labels[edges[:, 0]], labels[edges[:, 1]]
    cross = np.flatnonzero((la != lb) & (la >= 0) & (lb >= 0))
    n = int(labels.max()) + 1 if labels.size else 0
    a, b = np.minimum(la[cross], lb[cross]), np.maximum(la[cross], lb[cross])
    key = a.astype(np.int64) * max(n, 1) + b
    order = np.argsort(key, kind="stable")
    uk, start, count = np.unique(key[order], return_index=True, return_counts=True)
    keep = count >= min_pairs
    groups = [cross[order[s:s + c]] for s, c, k in zip(start, count, keep) if k]
    return uk[keep] // max(n, 1), uk[keep] % max(n, 1), count[keep], groups


def convex_groups(points: np.ndarray, normals: np.ndarray, edges: np.ndarray, labels: np.ndarray,
                  radius: float = 0.03, smooth_angle: float = 45.0, min_pairs: int = 4,
                  min_band: int = 5, step: float = 0.01) -> np.ndarray:
    """The object of each piece: pieces joined across convex or smooth connections (see the module).

    Parameters
    ----------
    points, normals : (N, 3)
        Points (metres) and unit normals towards the camera.
    edges : (E, 2)
        Neighbour pairs (indices into ``points``) that may join pieces.
    labels : (N,)
        Piece of each point (step-1 segments; -1 none).
    radius : float
        Neighbourhood of a connection's middle in which both pieces are measured (metres).
    smooth_angle : float
        Normals closer than this (degrees) make a smooth connection, joined even when
        concave, unless the two pieces are offset along their normal by more than
        ``step`` (metres): two parallel faces at different depths (a box set back on
        another, its side above the lower one's side) are a step, not one surface.
    min_pairs : int
        Connections over fewer boundary edges are ignored (corner contacts).
    min_band : int
        A piece with fewer points near the connection cannot be measured there; such a
        connection joins (the split errs towards whole objects). Five points give a
        centroid and a mean normal; chosen on the tuning contact scenes, where 15 (the
        earlier value) joined a cylinder's top to the front of the box behind it, as the
        top's band held 14 points (60 scenes: side by side 82.0 -> 88.5 % found whole;
        the mOSD learn split and 30 validation scenes of the paper's kind unchanged).

    Returns
    -------
    (S,) int
        Group of each piece ``0..S-1``, groups numbered from 0.

    Examples
    --------
    Two planes meeting at a right angle, seen from above: a ridge (convex) joins them, a
    valley (concave) does not.

    >>> x = np.linspace(-0.05, 0.05, 21)
    >>> xx, yy = np.meshgrid(x, x)
    >>> def fold(sign):                        # camera at the origin looking along +z
    ...     z = 1.0 - sign * np.abs(xx)        # sign +1: the middle is furthest (a valley)
    ...     p = np.stack([xx, yy, z], -1).reshape(-1, 3)
    ...     n = np.stack([-sign * np.sign(xx) / 2 ** .5, 0 * xx, -np.ones_like(xx) / 2 ** .5], -1).reshape(-1, 3)
    ...     lab = (xx.ravel() > 0).astype(int)
    ...     i = np.arange(len(p)).reshape(21, 21)
    ...     e = np.concatenate([np.stack([i[:, :-1].ravel(), i[:, 1:].ravel()], 1),
    ...                         np.stack([i[:-1].ravel(), i[1:].ravel()], 1)])
    ...     return convex_groups(p, n, e, lab, smooth_angle=20.0).tolist()
    >>> fold(-1), fold(+1)                     # ridge, valley
    ([0, 0], [0, 1])
    """
    labels = np.asarray(labels)
    n_seg, pa, pb, join, _ = judged_connections(points, normals, edges, labels, radius, smooth_angle, min_pairs,
                                                min_band, step)
    return _groups(n_seg, pa, pb, join)


def judged_connections(points, normals, edges, labels, radius: float = 0.03, smooth_angle: float = 45.0,
                       min_pairs: int = 4, min_band: int = 5, step: float = 0.01):
    """Every connection between adjacent pieces and whether :func:`convex_groups` joins it.

    Returns
    -------
    n_pieces : int
    a, b : (C,) int
        The two pieces of each connection (``a < b``).
    join : (C,) bool
    mids : (C, 3)
        The middle of each connection's shared boundary.
    """
    return _judged(points, normals, edges, labels, radius, smooth_angle, min_pairs, min_band, step)[:5]


def _judged(points, normals, edges, labels, radius, smooth_angle, min_pairs, min_band, step):
    """:func:`judged_connections`, and each connection's boundary edges (as :func:`piece_connections`)."""
    n_seg = int(labels.max()) + 1 if labels.size and labels.max() >= 0 else 0
    pa, pb, _, boundary = piece_connections(labels, edges, min_pairs) if n_seg else (np.zeros(0, np.int64),) * 4
    if not len(pa):
        return n_seg, np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, bool), np.zeros((0, 3)), []
    pa, pb, mids = pa.astype(np.int64), pb.astype(np.int64), _boundary_middles(points, edges, boundary)
    join = _judge(points, normals, _piece_slices(labels, n_seg), pa, pb, mids, radius, smooth_angle, step, min_band)
    return n_seg, pa, pb, join, mids, boundary


def _piece_slices(labels: np.ndarray, n: int):
    """``(order, start)``: the points of piece ``i`` are ``order[start[i]:start[i + 1]]`` (one argsort)."""
    order = np.argsort(labels, kind="stable")
    return order, np.searchsorted(labels[order], np.arange(n + 1))


def _boundary_middles(points, edges, boundary) -> np.ndarray:
    """(C, 3): the middle of each connection's boundary edges (``boundary`` as :func:`piece_connections`)."""
    return np.array([0.5 * (points[edges[g, 0]] + points[edges[g, 1]]).mean(0) for g in boundary]).reshape(-1, 3)


def _judge(points, normals, slices, pa, pb, mids, radius, smooth_angle, step, min_band) -> np.ndarray:
    """:func:`_judge_connections` with its arguments in the compiled function's types."""
    order, start = slices
    return _judge_connections(np.ascontiguousarray(points, np.float64), np.ascontiguousarray(normals, np.float64),
                              order, start, pa, pb, np.ascontiguousarray(mids, np.float64), radius * radius,
                              math.cos(math.radians(smooth_angle)), step, min_band)


def _groups(n_seg: int, pa, pb, join) -> np.ndarray:
    """Connected components of the pieces over the joined connections."""
    if n_seg == 0:
        return np.zeros(0, np.int64)
    graph = coo_matrix((np.ones(int(join.sum())), (pa[join], pb[join])), shape=(n_seg, n_seg))
    return connected_components(graph, directed=False)[1]


def _mean_normals(labels, n_seg, normals):
    """Unit mean normal of every piece."""
    own = labels >= 0
    mean_n = np.stack([np.bincount(labels[own], normals[own, c], minlength=n_seg) for c in range(3)], 1)
    return mean_n / np.maximum(np.linalg.norm(mean_n, axis=1, keepdims=True), 1e-12)


def stacked_groups(points: np.ndarray, normals: np.ndarray, edges: np.ndarray, labels: np.ndarray,
                   plane: np.ndarray, radius: float = 0.03, smooth_angle: float = 45.0,
                   min_pairs: int = 4, min_piece: int = 60, face_angle: float = 30.0, margin: float = 0.01,
                   min_band: int = 5, step: float = 0.01, min_above: int = 10, rising_pairs: int = 8,
                   rise: float = 0.002, wall_angle: float = 40.0, wall_height: float = 0.03):
    """:func:`convex_groups`, with stacked objects cut apart at their contact height (see the module).

    Parameters
    ----------
    points, normals, edges, labels, radius, smooth_angle, min_pairs, min_band, step
        As :func:`convex_groups`.
    plane : (4,)
        The support plane ``(n, c)``: ``n . p + c`` is a point's height above it (metres),
        ``n`` the unit normal out of the desk.
    min_piece : int
        A piece is cut only when at least this many of its points lie more than
        ``margin`` below the contact height ...
    min_above : int
        ... and at least this many more than ``margin`` above it. Fewer than
        ``min_piece`` are enough: where step 1 grew the lower box's front a little way
        up the upper box's, that strip joins the upper box to the lower one. Whatever is
        cut off above a contact counts as above it, however little of it rises past the
        margin. Chosen on the first 40 tuning contact scenes together with the two rules
        of the module's last paragraph (2026-12-25; from 1 to 20 points alike, 40 and 60
        worse): found whole there, stacks 82.1 -> 90.7 %, all kinds 83.7 -> 88.3 %; on the
        next 40, all kinds 77.5 -> 80.9 %; on the mOSD learn split 95.9 -> 96.6 %; 30
        validation scenes of the paper's kind identical.
    rising_pairs, rise, wall_angle, wall_height : int, float, float, float
        A joined connection between a face that looks up and a wall is a contact when at
        least ``rising_pairs`` of its boundary pairs have the wall's point more than
        ``rise`` metres above the face's, with that point's normal within ``wall_angle``
        degrees of horizontal, and the wall reaches ``wall_height`` metres above the face
        (0 pairs: never; see the module). Chosen on the tuning contact scenes, the mOSD
        learn split and scenes of the paper's kind from the training and validation seeds
        (2026-12-25): on the first 40 tuning scenes found whole 88.3 -> 91.0 % (stacks
        90.7 -> 96.4 %); on the next 40, 80.9 -> 84.3 %; on the learn split unchanged at 8
        pairs (4 pairs, or 1 mm, cut one cylindric object there; 3 mm loses an aligned
        row). Noise alone lets 10-20 % of a flat rim's pairs "rise" by 2 mm, so the last two
        conditions keep objects' own rims out: at 50 degrees a sphere's side rose from its
        cap (validation), and without ``wall_height`` a lying cylinder's end disk rose from
        its top strip (training scenes; the walls of stacks reach 6 cm and more above the
        face, 2 to 5 cm give the same counts); with both, the object labels of 230
        validation and 300 training scenes of the paper's kind are unchanged.
    face_angle : float
        A piece whose mean normal is within this angle (degrees) of ``up`` is a face
        that looks up (the top of a box something may stand on); one whose mean normal is
        within it of horizontal is a wall.
    margin : float
        Metres: what rises less than this above a contact height does not stand on it.

    Returns
    -------
    pieces : (N,) int
        ``labels`` with the cut pieces' upper parts as new pieces (-1 kept).
    group : (P,) int
        Group of each of those pieces, as :func:`convex_groups`.

    Examples
    --------
    A 5 cm box flush on a 10 cm box, seen from the front: step 1 grew one front piece over
    both; the lower box's top (right of the upper box) meets the upper box's side along a
    concave edge. Convexity alone keeps one object; the front is cut at the top's height.

    >>> from scipy.spatial import cKDTree
    >>> def patch(u, v, f):                   # f(a, b) on a 5 mm grid over u x v
    ...     a, b = np.meshgrid(np.arange(*u, 0.005), np.arange(*v, 0.005))
    ...     return np.stack(f(a.ravel(), b.ravel()), 1)
    >>> front = patch((0, 0.1), (0, 0.2), lambda x, z: (x, 0 * x, z))
    >>> front = front[(front[:, 2] < 0.1) | (front[:, 0] < 0.05)]
    >>> top = patch((0.055, 0.1), (0.005, 0.1), lambda x, y: (x, y, 0 * x + 0.1))
    >>> side = patch((0.005, 0.1), (0.1, 0.2), lambda y, z: (0 * y + 0.05, y, z))
    >>> pts, n = np.r_[front, top, side], [len(front), len(top), len(side)]
    >>> nrm = np.repeat([[0, -1.0, 0], [0, 0, 1.0], [1.0, 0, 0]], n, axis=0)
    >>> lab = np.repeat([0, 1, 2], n)
    >>> e = np.array(sorted(cKDTree(pts).query_pairs(0.008)))
    >>> convex_groups(pts, nrm, e, lab).tolist()
    [0, 0, 0]
    >>> pieces, group = stacked_groups(pts, nrm, e, lab, np.array([0, 0, 1.0, 0]))
    >>> obj = group[pieces]
    >>> lower = np.r_[obj[:n[0]][front[:, 2] < 0.1], obj[n[0]:n[0] + n[1]]]
    >>> upper = np.r_[obj[:n[0]][front[:, 2] > 0.1], obj[n[0] + n[1]:]]
    >>> len(set(lower)), len(set(upper)), set(lower) & set(upper)
    (1, 1, set())
    """
    labels = np.asarray(labels)
    up, offset = np.asarray(plane[:3], np.float64), float(plane[3])
    height = np.asarray(points, np.float64) @ up + offset
    n_seg, pa, pb, join, mids, boundary = _judged(points, normals, edges, labels, radius, smooth_angle, min_pairs,
                                                  min_band, step)
    if not len(pa):
        return labels, _groups(n_seg, pa, pb, join)
    members = _members(labels, n_seg)                  # the points of every piece
    mean_up = _mean_normals(labels, n_seg, normals) @ up
    looks_up = mean_up > math.cos(math.radians(face_angle))
    wall = np.abs(mean_up) < math.sin(math.radians(face_angle))        # within face_angle of vertical
    med0 = np.array([np.median(height[m]) if len(m) else 0.0 for m in members])   # every piece's height
    tier = looks_up[pa] & looks_up[pb] & (np.abs(med0[pa] - med0[pb]) > margin)    # two tops, one above the other
    join = join & ~tier
    group = _groups(n_seg, pa, pb, join)
    new, n_new, contacts, cut_at = labels.copy(), n_seg, set(), {}
    steep = np.abs(np.asarray(normals, np.float64) @ up) < math.sin(math.radians(wall_angle))
    rising = _rising(edges, labels, height, steep, pa, pb, boundary, join & (group[pa] == group[pb]), looks_up, wall,
                     rising_pairs, rise) if rising_pairs else np.zeros((len(pa), 2), bool)
    for k in np.flatnonzero((~join | rising.any(1)) & (group[pa] == group[pb])):   # concave or rising, yet joined
        for side, (face, riser) in enumerate(((pa[k], pb[k]), (pb[k], pa[k]))):
            if join[k] and not rising[k, side]:
                continue
            if not looks_up[face] or (looks_up[riser] and not (tier[k] and med0[riser] > med0[face])):
                continue
            h0 = float(med0[face])
            top = height[members[riser]].max()
            if top <= h0 + (wall_height if join[k] else margin) or (group[face], h0) in contacts:
                continue
            contacts.add((int(group[face]), h0))
            for piece in np.flatnonzero(group == group[face]):
                m = members[piece][new[members[piece]] == piece]     # what earlier cuts left of it
                if piece == face or ((height[m] > h0 + margin).sum() < min_above
                                     or (height[m] < h0 - margin).sum() < min_piece):
                    continue
                new[m[height[m] > h0]] = n_new
                cut_at[n_new] = (int(group[face]), h0)      # the part above this contact
                n_new += 1
    if not contacts:
        return labels, group
    n2, slices2 = n_new, _piece_slices(new, n_new)
    if n_new == n_seg:                               # contacts, but nothing to cut: the first pass's connections
        pa2, pb2, join2, mids2 = pa, pb, join, mids
    else:
        pa2, pb2, join2, mids2 = _rejudged(points, normals, edges, labels, new, slices2, n_seg, pa, pb, join, radius,
                                           smooth_angle, min_pairs, min_band, step)
    parent = np.zeros(n2, np.int64)                  # the piece each new piece was cut from
    parent[new[new >= 0]] = labels[new >= 0]
    join2 &= parent[pa2] != parent[pb2]              # the parts of a cut piece never join each other directly
    mid_h = mids2 @ up + offset                      # heights of the boundary middles
    med = np.zeros(n2)                               # median heights of the pieces of the cut groups
    order2, start2 = slices2
    for p in np.flatnonzero(np.isin(group[parent], [g for g, _ in contacts])):
        med[p] = np.median(height[order2[start2[p]:start2[p + 1]]])
    for g, h0 in contacts:                           # nor anything across the contact, within its group
        above = med > h0 + margin
        above[[p for p, c in cut_at.items() if c == (g, h0)]] = True     # what was cut off above it, all of it
        join2 &= ~((group[parent[pa2]] == g) & (above[pa2] != above[pb2]) & (np.abs(mid_h - h0) < 2 * margin))
    return new, _groups(n2, pa2, pb2, join2)


def _rising(edges, labels, height, steep, pa, pb, boundary, which, looks_up, wall, min_pairs: int, rise: float):
    """``(C, 2)`` bool: connection ``k`` (among ``which``) joins a face that looks up (``pa[k]``:
    column 0, ``pb[k]``: column 1) to a wall that rises from it along at least ``min_pairs`` of their
    boundary edges, each wall point more than ``rise`` metres above its neighbour on the face and
    itself ``steep`` (its normal near horizontal)."""
    out = np.zeros((len(pa), 2), bool)
    for k in np.flatnonzero(which & ((looks_up[pa] & wall[pb]) | (looks_up[pb] & wall[pa]))):
        i, j = edges[boundary[k], 0], edges[boundary[k], 1]
        a_first = labels[i] == pa[k]
        ia, ib = np.where(a_first, i, j), np.where(a_first, j, i)       # each pair's point on pa[k], on pb[k]
        out[k] = (looks_up[pa[k]] and ((height[ib] > height[ia] + rise) & steep[ib]).sum() >= min_pairs,
                  looks_up[pb[k]] and ((height[ia] > height[ib] + rise) & steep[ia]).sum() >= min_pairs)
    return out


def _members(labels: np.ndarray, n: int) -> list:
    """The point indices of every label ``0..n-1`` (one argsort, instead of a mask per label)."""
    order, start = _piece_slices(labels, n)
    return [order[start[i]:start[i + 1]] for i in range(n)]


def _rejudged(points, normals, edges, labels, new, slices, n_seg, pa, pb, join, radius, smooth_angle, min_pairs,
              min_band, step):
    """The connections of the cut pieces ``new`` (``slices``: their :func:`_piece_slices`) as
    :func:`judged_connections` gives them, judging afresh only those that touch a cut piece:
    between two uncut pieces the boundary, and so the judgment, is that of the first pass
    (``labels``, ``pa``, ``pb``, ``join``). Returns ``a, b, join, mids``."""
    n2 = len(slices[1]) - 1
    pa2, pb2, _, boundary = piece_connections(new, edges, min_pairs)
    pa2, pb2, mids = pa2.astype(np.int64), pb2.astype(np.int64), _boundary_middles(points, edges, boundary)
    cut = np.zeros(n2, bool)
    cut[np.unique(labels[(new != labels) & (labels >= 0)])] = True     # pieces that lost points
    cut[n_seg:] = True                                                 # and the parts cut off them
    fresh = cut[pa2] | cut[pb2]
    before = dict(zip(zip(pa.tolist(), pb.tolist()), join.tolist()))
    join2 = np.array([before.get((a, b), True) for a, b in zip(pa2.tolist(), pb2.tolist())], bool)
    if fresh.any():
        join2[fresh] = _judge(points, normals, slices, pa2[fresh], pb2[fresh], mids[fresh], radius, smooth_angle,
                              step, min_band)
    return pa2, pb2, join2, mids


@numba.njit(cache=True)
def _judge_connections(points, normals, order, start, pa, pb, mids, r2, cos_smooth, step,
                       min_band):  # pragma: no cover - compiled
    """Join (True) or cut each connection ``k`` between pieces ``pa[k]`` and ``pb[k]``, measured within
    ``sqrt(r2)`` of ``mids[k]`` (see :func:`convex_groups`)."""
    join = np.zeros(len(pa), np.bool_)
    for k in range(len(pa)):
        sums = np.zeros((2, 6))                 # per piece: point sum, normal sum
        count = np.zeros(2, np.int64)
        for side in range(2):
            piece = pa[k] if side == 0 else pb[k]
            for t in range(start[piece], start[piece + 1]):
                i = order[t]
                d0, d1, d2 = points[i, 0] - mids[k, 0], points[i, 1] - mids[k, 1], points[i, 2] - mids[k, 2]
                if d0 * d0 + d1 * d1 + d2 * d2 < r2:
                    count[side] += 1
                    for c in range(3):
                        sums[side, c] += points[i, c]
                        sums[side, 3 + c] += normals[i, c]
        if count[0] < min_band or count[1] < min_band:
            join[k] = True
            continue
        na, nb, d = np.zeros(3), np.zeros(3), np.zeros(3)
        for c in range(3):
            na[c], nb[c] = sums[0, 3 + c] / count[0], sums[1, 3 + c] / count[1]
            d[c] = sums[0, c] / count[0] - sums[1, c] / count[1]
        la, lb = max(math.sqrt((na * na).sum()), 1e-12), max(math.sqrt((nb * nb).sum()), 1e-12)
        na /= la
        nb /= lb
        s = na + nb
        smooth = (na * nb).sum() > cos_smooth and abs((s * d).sum()) / max(math.sqrt((s * s).sum()), 1e-12) < step
        join[k] = smooth or ((na - nb) * d).sum() > 0
    return join
