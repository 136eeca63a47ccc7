"""Which estimate belongs to which true object: the one matching rule of every experiment.

A true object is matched to the estimated object that holds most of its pixels
(:func:`estimate_of_each_object`); a found object's true primitive is the majority
ground truth of its pixels (:func:`majority_truth`).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def estimate_of_each_object(object_id: np.ndarray, object_label: np.ndarray, n_objects: int) -> np.ndarray:
    """For each true object ``0..n_objects-1``, the estimated object holding most of its pixels (-1: none).

    Parameters
    ----------
    object_id : array of int
        True object per pixel (-1: none).
    object_label : array of int
        Estimated object per pixel (-1: support, invalid or unassigned).

    Examples
    --------
    >>> estimate_of_each_object(np.array([0, 0, 0, 1, -1]), np.array([2, 2, 5, -1, 2]), 3)
    array([ 2, -1, -1])
    """
    gt, est = np.asarray(object_id).ravel(), np.asarray(object_label).ravel()
    out = np.full(n_objects, -1, np.int64)
    for i in range(n_objects):
        m = (gt == i) & (est >= 0)
        if m.any():
            lab, cnt = np.unique(est[m], return_counts=True)
            out[i] = int(lab[np.argmax(cnt)])
    return out


def majority_truth(truth: np.ndarray, object_label: np.ndarray, labels, n_classes: int = 3) -> np.ndarray:
    """The majority true class (e.g. object primitive) of the pixels of each estimated object in ``labels``.

    -1 where none of an object's pixels has a class.

    Examples
    --------
    >>> majority_truth(np.array([1, 1, 0, -1]), np.array([0, 0, 0, 1]), [0, 1])
    array([ 1, -1])
    """
    truth, est = np.asarray(truth).ravel(), np.asarray(object_label).ravel()
    out = []
    for o in labels:
        v = truth[est == o]
        v = v[v >= 0]
        out.append(int(np.bincount(v, minlength=n_classes).argmax()) if len(v) else -1)
    return np.array(out, int)


def match_objects(scan, result) -> pd.DataFrame:
    """One row per true object of a simulated scan, against the estimate that covers it most.

    Columns: ``true`` and ``predicted`` primitive, ``correct``, ``size_error`` (largest
    absolute difference of the extents, metres; a box's footprint edges compared in either
    order), ``center_error`` (metres), ``axis_error_deg`` (cylinders), ``found`` (an
    estimate exists).
    """
    from ..primitives import ObjectPrimitive
    from ..scene import ObjectSpec

    by_label = {o.object_label: o for o in result.objects}
    T_cw = np.linalg.inv(scan.T_world_camera)
    found = estimate_of_each_object(scan.labels["object_id"], result.segmentation.object_label,
                                    len(scan.meta["objects"]))
    rows = []
    for i, d in enumerate(scan.meta["objects"]):
        spec = ObjectSpec.from_dict(d)
        row = {"object": i, "true": spec.primitive.label, "predicted": "", "correct": False, "found": False,
               "size_error": math.nan, "center_error": math.nan, "axis_error_deg": math.nan}
        if found[i] >= 0:
            o = by_label.get(int(found[i]))
            if o is not None:
                row.update(found=True, predicted=o.primitive.label, correct=o.primitive == spec.primitive)
                if o.fit is not None and o.primitive == spec.primitive:
                    f, e = o.fit.extents, np.asarray(spec.extents)
                    if spec.primitive == ObjectPrimitive.HEXAHEDRON:
                        R = spec.T_world_object[:3, :3]
                        up_axis = int(np.argmax(np.abs(R[2])))
                        foot = np.sort(np.delete(e, up_axis))
                        row["size_error"] = float(np.abs(np.r_[np.sort(f[:2]) - foot, f[2] - e[up_axis]]).max())
                    else:
                        row["size_error"] = float(np.abs(f - e).max())
                    c_true = T_cw[:3, :3] @ spec.T_world_object[:3, 3] + T_cw[:3, 3]
                    row["center_error"] = float(np.linalg.norm(o.fit.center - c_true))
                    if spec.primitive == ObjectPrimitive.CYLINDER:
                        a_true = T_cw[:3, :3] @ spec.T_world_object[:3, 2]
                        cos = abs(float(a_true @ o.fit.rotation[:, 2]))
                        row["axis_error_deg"] = math.degrees(math.acos(min(1.0, cos)))
        rows.append(row)
    return pd.DataFrame(rows)
