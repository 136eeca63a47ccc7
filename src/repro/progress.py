"""Progress bars for long work: in a terminal and in JupyterLab, never in the built book.

:func:`bar` is ``tqdm.auto.tqdm`` (a text bar in a terminal, a widget in JupyterLab)
unless switched off by the caller or by the environment variable :data:`QUIET_ENV`,
which :func:`repro.reproduce.run_notebooks` sets for the notebooks it executes, so the
book shows no "0%|" text blocks.
"""

from __future__ import annotations

import os

QUIET_ENV = "REPRO_NO_PROGRESS"
"""Set to ``1`` to switch every progress bar off (the book's notebook runs do)."""


def bar(iterable=None, *, desc: str, total: int | None = None, enabled: bool = True, mininterval: float = 2.0):
    """A progress bar over ``iterable`` (or a manual one with ``total``), shown only where it helps.

    Examples
    --------
    >>> sum(bar(range(3), desc="demo", enabled=False))
    3
    """
    from tqdm.auto import tqdm

    quiet = os.environ.get(QUIET_ENV, "") not in ("", "0")
    return tqdm(iterable, desc=desc, total=total, disable=quiet or not enabled, mininterval=mininterval)
