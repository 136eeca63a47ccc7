"""Rates with 95 % Wilson intervals, confusion matrices and paired tests: the statistics of every table.

Every results table that reports a success rate builds its row with :func:`rate_row`, so
the columns ``successes, rate, ci_low, ci_high`` mean the same thing everywhere.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial rate (``(nan, nan)`` for ``n = 0``).

    Examples
    --------
    >>> lo, hi = wilson_interval(9, 10)
    >>> round(lo, 3), round(hi, 3)
    (0.596, 0.982)
    """
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate_row(successes: int, n: int) -> dict:
    """``{"successes", "rate", "ci_low", "ci_high"}`` of ``successes`` out of ``n`` (NaN rate for ``n = 0``).

    Examples
    --------
    >>> r = rate_row(9, 10)
    >>> r["rate"], round(r["ci_low"], 3)
    (0.9, 0.596)
    """
    lo, hi = wilson_interval(successes, n)
    return {"successes": int(successes), "rate": successes / n if n else math.nan, "ci_low": lo, "ci_high": hi}


def pct(x, digits: int = 1) -> str:
    """A share as a percentage in the book's style ("—" where it is not a number).

    Examples
    --------
    >>> pct(0.99631), pct(0.5, 0), pct(float("nan"))
    ('99.6 %', '50 %', '—')
    """
    x = float(x)
    return "—" if math.isnan(x) else f"{100 * x:.{digits}f} %"


def rate_text(rate: float, ci_low: float, ci_high: float, digits: int = 1) -> str:
    """A rate and its 95 % interval as the book prints them.

    Examples
    --------
    >>> rate_text(0.9815, 0.9664, 0.9899), rate_text(0.8, 0.627, 0.905, 0)
    ('98.2 % (96.6–99.0)', '80 % (63–90)')
    """
    return f"{100 * rate:.{digits}f} % ({100 * ci_low:.{digits}f}–{100 * ci_high:.{digits}f})"


def confusion_matrix(truth, predicted, n_classes: int) -> np.ndarray:
    """Counts ``cm[true, predicted]``."""
    cm = np.zeros((n_classes, n_classes), np.int64)
    np.add.at(cm, (np.asarray(truth, int), np.asarray(predicted, int)), 1)
    return cm


def per_class_rates(cm: np.ndarray, names) -> dict:
    """Recall of each class (share of its samples predicted right), keyed ``rate_<name>``.

    A class without samples gets NaN, not 0.

    >>> per_class_rates(np.array([[3, 1], [0, 0]]), ["a", "b"])
    {'rate_a': 0.75, 'rate_b': nan}
    """
    cm = np.asarray(cm)
    total = cm.sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rec = np.where(total > 0, np.diag(cm) / np.maximum(total, 1), np.nan)
    return {f"rate_{n.replace(' ', '_')}": float(r) for n, r in zip(names, rec)}


def class_rate_table(cm: np.ndarray, names, total: str = "all") -> pd.DataFrame:
    """Per true class of a confusion matrix, and over all: how many samples, how many right,
    and the rate with its 95 % interval as text (:func:`rate_text`).

    Examples
    --------
    >>> class_rate_table(np.array([[9, 1], [0, 10]]), ["box", "can"])["right (95 % interval)"].tolist()
    ['90.0 % (59.6–98.2)', '100.0 % (72.2–100.0)', '95.0 % (76.4–99.1)']
    """
    cm = np.asarray(cm)
    counts = [(str(n), int(cm[i].sum()), int(cm[i, i])) for i, n in enumerate(names)]
    counts.append((total, int(cm.sum()), int(np.trace(cm))))
    rows = []
    for name, n, right in counts:
        r = rate_row(right, n)
        rows.append({"class": name, "n": n, "right": right,
                     "right (95 % interval)": rate_text(r["rate"], r["ci_low"], r["ci_high"]) if n else ""})
    return pd.DataFrame(rows).set_index("class")


def paired_comparison(pred: pd.DataFrame, a: str, b: str) -> dict:
    """Two methods on the same items: who is right where the other is wrong (exact McNemar test).

    ``pred`` has a ``truth`` column and one column per method. Returns the counts
    ``a_only`` (``a`` right, ``b`` wrong), ``b_only`` and the two-sided p-value of the
    exact McNemar test (a binomial test of ``a_only`` among the discordant items).
    """
    from scipy.stats import binomtest

    ra, rb = pred[a] == pred.truth, pred[b] == pred.truth
    a_only, b_only = int((ra & ~rb).sum()), int((~ra & rb).sum())
    p = binomtest(a_only, a_only + b_only, 0.5).pvalue if a_only + b_only else 1.0
    return {"methods": f"{a} vs {b}", "items": len(pred), "a_only": a_only, "b_only": b_only, "p_value": float(p)}
