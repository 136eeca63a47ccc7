"""Numbers for the chapters' prose, computed in the notebook and glued into the text.

A chapter states a result as ``{glue:md}`fig7_proposed``` in its Markdown and computes
it in a code cell with ``prose.glue(fig7_proposed=prose.pct(rate))``; myst-nb puts the
value into the sentence when the book is built, so the text always says what the table
beside it shows. (In JupyterLab the Markdown shows the role; the value is in the cell's
output metadata.)
"""

from __future__ import annotations

import math


def pct(x, digits: int = 1) -> str:
    """A share as a percentage in the book's style.

    Examples
    --------
    >>> pct(0.99631), pct(0.5, 0)
    ('99.6 %', '50 %')
    """
    x = float(x)
    return "—" if math.isnan(x) else f"{100 * x:.{digits}f} %"


def points(x, digits: int = 1) -> str:
    """A difference of two shares in percentage points.

    Examples
    --------
    >>> points(0.0184)
    '1.8 points'
    """
    return f"{100 * float(x):.{digits}f} points"


def num(x, digits: int = 0) -> str:
    """A plain number (a count with ``digits=0``).

    Examples
    --------
    >>> num(542), num(0.0854, 3)
    ('542', '0.085')
    """
    return f"{float(x):.{digits}f}" if digits else f"{int(round(float(x)))}"


def glue(**texts: str) -> None:
    """Glue each ``name=text`` for ``{glue:md}`name``` in the chapter's Markdown (nothing is displayed)."""
    from IPython.display import Markdown
    from myst_nb import glue as _glue

    for name, text in texts.items():
        _glue(name, Markdown(str(text)), display=False)


def tidy(table, digits: int = 3):
    """A table as the book shows it: whole numbers without decimals, other numbers rounded
    to ``digits``, missing values blank.

    Examples
    --------
    >>> import pandas as pd
    >>> tidy(pd.DataFrame({"a": [35.0, 0.94321], "b": [None, "x"]})).to_dict("list")
    {'a': ['35', '0.943'], 'b': ['', 'x']}
    """
    def cell(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return ""
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return f"{int(round(v))}" if float(v).is_integer() else f"{v:.{digits}f}"
        return v

    return table.map(cell)


def rate_table(table, index: str = "method", columns: str | None = None):
    """Rates as the book shows them: ``"98.7 % (97.4–99.4)"`` (the rate and its 95 % interval)
    per ``index`` row, pivoted over ``columns`` (one column per value) where given.

    ``table`` has the columns ``rate``, ``ci_low`` and ``ci_high`` (and ``successes``, ``n``
    where known), as :func:`repro.eval.rates.rate_row` writes them.
    """
    from .eval.rates import rate_text

    t = table.copy()
    t["right (95 % interval)"] = [rate_text(r, lo, hi) for r, lo, hi in zip(t.rate, t.ci_low, t.ci_high)]
    if columns is None:
        keep = [c for c in ("n", "successes") if c in t] + ["right (95 % interval)"]
        return t.set_index(index)[keep]
    return t.pivot(index=index, columns=columns, values="right (95 % interval)").reindex(
        list(dict.fromkeys(t[index])))
