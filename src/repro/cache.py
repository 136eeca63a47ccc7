"""The artifact cache: every slow product of the book, keyed by what made it.

The products form a chain: scans -> segment (and object) data sets -> networks and the
baselines' learnt parameters. Each link is a :class:`Stage` declared once in
:data:`STAGES`. The key of a cache entry (:func:`key`) hashes

- the entry's *resolved* configuration (what ``"auto"`` settings became on this machine,
  thread counts), as a JSON-friendly dict;
- the stage's explicit ``version``, which the author bumps when the stage's output
  changes (a new noise model, a changed segmentation rule, another layer);
- the keys of its parent entries, so a change anywhere up the chain flows down;
- the versions of the libraries that shape the stage's output (e.g. torch, open3d).

Source text is never hashed: a docstring or comment edit invalidates nothing. The price
is discipline: **when you change what a module computes, bump the version of every
stage whose ``made_by`` names it** (the children follow by themselves).

Entries are written atomically (a temporary file in the same folder, then a rename); an
entry that cannot be read back (truncated, corrupt, from an incompatible version) is
rebuilt with a :class:`CacheWarning`. Next to each entry a small JSON file records the
key's contents, so ``build/`` can be audited: which configuration made this network?

Examples
--------
>>> k = key("scans", {"n_objects": 10})
>>> k.digest == key("scans", {"n_objects": 10}).digest
True
>>> k.digest == key("scans", {"n_objects": 9}).digest
False
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib.metadata
import json
import os
import tempfile
import warnings
from pathlib import Path
from typing import Callable, Sequence

from . import paths


class CacheWarning(UserWarning):
    """A cache entry could not be read back and is being rebuilt."""


class ReuseScope:
    """An in-memory table of answers that exists only inside ``with scope.active():``.

    The build-folder cache above keeps artifacts between runs; this keeps the answers of a
    deterministic function within one experiment (:func:`repro.segmentation.reused_segmentations`,
    :func:`repro.network.reused_likelihoods`). ``table`` is ``None`` outside the context; a
    nested context shares the outer one's table, and the table goes when the outermost ends.

    >>> scope = ReuseScope()
    >>> with scope.active():
    ...     scope.table["k"] = 1
    ...     with scope.active():
    ...         inner = scope.table.get("k")
    >>> inner, scope.table
    (1, None)
    """

    def __init__(self) -> None:
        self.table: dict | None = None

    @contextlib.contextmanager
    def active(self):
        outer = self.table
        if outer is None:
            self.table = {}
        try:
            yield
        finally:
            self.table = outer


@dataclasses.dataclass(frozen=True)
class Stage:
    """One link of the artifact chain.

    Attributes
    ----------
    name : str
        Stage name, also the prefix of its files.
    version : int
        Bump it when the stage's output changes for the same configuration.
    folder : str
        Sub-folder of the build folder.
    parents : tuple of str
        Names of the stages whose entries this one is made from.
    libraries : tuple of str
        Distributions whose version shapes the output (``importlib.metadata`` names).
    made_by : tuple of str
        The modules whose computations decide the output: edit one of them in a way that
        changes results and this stage's ``version`` must go up.
    """

    name: str
    version: int
    folder: str
    parents: tuple = ()
    libraries: tuple = ()
    made_by: tuple = ()


STAGES: dict[str, Stage] = {s.name: s for s in (
    Stage("scans", 2, "scans", (), ("numpy", "scipy"),          # 2: colour shaded from the exact hits
          ("repro.scene", "repro.camera", "repro.raycast")),
    Stage("segments", 1, "datasets", ("scans",), ("numpy", "scipy", "open3d", "numba"),
          ("repro.segmentation", "repro.voxel", "repro.training")),
    Stage("surface-network", 1, "models", ("segments",), ("torch",),
          ("repro.network", "repro.training")),
    Stage("real-segments", 1, "datasets", (), ("numpy", "scipy", "open3d", "numba"),
          ("repro.data.mosd", "repro.real_experiment", "repro.real_training", "repro.segmentation", "repro.voxel")),
    Stage("real-surface-network", 1, "models", ("segments", "real-segments"), ("torch",),
          ("repro.network", "repro.real_training")),
    Stage("rounded-segments", 1, "datasets", (), ("numpy", "scipy", "open3d", "numba"),
          ("repro.data.rounded", "repro.everyday", "repro.camera", "repro.segmentation", "repro.voxel")),
    Stage("rounded-surface-network", 1, "models", ("segments", "rounded-segments"), ("torch",),
          ("repro.network", "repro.data.rounded")),
    Stage("objects", 1, "datasets", ("scans",), ("numpy", "scipy", "open3d", "numba"),
          ("repro.segmentation", "repro.voxel", "repro.baselines.end_to_end")),
    Stage("end-to-end-network", 1, "models", ("objects",), ("torch",),
          ("repro.network", "repro.baselines.end_to_end")),
    Stage("curvature-features", 1, "datasets", ("scans",), ("numpy", "scipy", "open3d", "numba"),
          ("repro.segmentation", "repro.baselines.curvature")),
    Stage("superquadric-exponents", 1, "datasets", ("scans",), ("numpy", "scipy", "open3d", "numba"),
          ("repro.segmentation", "repro.baselines.superquadric")),
    # grasp-trials 2: lowest point from the shape, not the AABB; 3: ordered contact pairs
    Stage("grasp-trials", 3, "trials", ("surface-network", "rounded-surface-network"),
          ("numpy", "scipy", "open3d", "numba", "pybullet", "torch", "ompl", "example-robot-data"),
          ("repro.sim.settings", "repro.sim.world", "repro.sim.trial", "repro.sim.robot", "repro.sim.planning",
           "repro.pipeline", "repro.grasp", "repro.fitting", "repro.fusion", "repro.everyday", "repro.scene",
           "repro.camera", "repro.raycast")),
)}
"""Every stage of the chain, by name."""


@dataclasses.dataclass(frozen=True)
class Key:
    """A stage's cache key: ``digest`` (16 hex digits) and what was hashed (``payload``)."""

    stage: str
    digest: str
    payload: dict

    def __str__(self) -> str:
        return self.digest


def library_versions(names: Sequence[str]) -> dict:
    """Installed versions of the distributions ``names`` (``"absent"`` where not installed)."""
    out = {}
    for n in names:
        try:
            out[n] = importlib.metadata.version(n)
        except importlib.metadata.PackageNotFoundError:
            out[n] = "absent"
    return out


def key(stage: str, config: dict, parents: Sequence[Key] = ()) -> Key:
    """The key of an entry of ``stage`` made with ``config`` from the entries ``parents``.

    Parameters
    ----------
    stage : str
        A name in :data:`STAGES`.
    config : dict
        The resolved configuration (JSON-serializable; other values are turned to text).
    parents : sequence of Key
        Keys of the parent entries; each must belong to one of the stage's parent stages.

    Raises
    ------
    KeyError
        Unknown stage.
    ValueError
        A parent of a stage that is not declared as this stage's parent.
    """
    st = STAGES[stage]
    for p in parents:
        if p.stage not in st.parents:
            raise ValueError(f"stage {stage!r} is not made from {p.stage!r} (its parents: {st.parents})")
    payload = {"stage": st.name, "version": st.version,
               "config": json.loads(json.dumps(config, sort_keys=True, default=str)),
               "parents": [{"stage": p.stage, "key": p.digest} for p in parents],
               "libraries": library_versions(st.libraries)}
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]
    return Key(stage, digest, payload)


def path(k: Key, suffix: str = ".npz", item: str | None = None) -> Path:
    """Where the entry of key ``k`` lives.

    ``build/<folder>/<stage>-<digest><suffix>``, or for a stage with one file per item
    (scans: one per seed) ``build/<folder>/<digest>/<item><suffix>``.
    """
    base = paths.build_dir() / STAGES[k.stage].folder
    if item is not None:
        return base / k.digest / f"{item}{suffix}"
    return base / f"{k.stage}-{k.digest}{suffix}"


def write_atomic(target: Path, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``target``, then rename it to ``target``.

    A failure (or an interrupt) leaves no half-written file behind.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}-", suffix=target.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def read_or_discard(f: Path, read: Callable[[Path], object]):
    """``read(f)``, or ``None`` when ``f`` is missing or unreadable (then it is removed, with a warning)."""
    if not f.is_file():
        return None
    try:
        return read(f)
    except Exception as e:          # truncated, corrupt or foreign: rebuild it
        warnings.warn(f"cache entry {f} is unreadable ({type(e).__name__}: {e}); rebuilding it",
                      CacheWarning, stacklevel=3)
        f.unlink(missing_ok=True)
        return None


def load_or_make(k: Key, make: Callable[[], object], save: Callable[[object, str], None],
                 load: Callable[[Path], object], suffix: str = ".npz", item: str | None = None,
                 rebuild: bool = False):
    """The entry of key ``k``: read from the cache, or made by ``make()`` and stored.

    Parameters
    ----------
    k : Key
    make : callable
        ``make() -> value``, called only when the entry is missing, unreadable or ``rebuild``.
    save : callable
        ``save(value, tmp_path)`` writes the value to a file.
    load : callable
        ``load(path) -> value`` reads it back; any exception means "rebuild".
    suffix, item : see :func:`path`.
    rebuild : bool
        Make the entry even when a readable one exists.
    """
    f = path(k, suffix, item)
    if not rebuild:
        value = read_or_discard(f, load)
        if value is not None:
            return value
    value = make()
    write_atomic(f, lambda tmp: save(value, tmp))
    if item is None:
        write_atomic(f.with_name(f.name + ".json"),
                     lambda tmp: Path(tmp).write_text(json.dumps(k.payload, indent=1, sort_keys=True)))
    return value


def save_arrays(arrays: dict, tmp: str) -> None:
    """Write a dict of arrays as a compressed ``.npz`` (the ``save`` of :func:`load_or_make`)."""
    import numpy as np

    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)


def table_arrays(table, prefix: str = "table") -> dict:
    """A DataFrame as plain arrays (one per column, names and order kept): lossless, no pickles."""
    import numpy as np

    out = {f"{prefix}/columns": np.array(list(table.columns), dtype=str)}
    for i, c in enumerate(table.columns):
        col = table[c]
        out[f"{prefix}/{i}"] = col.to_numpy(dtype=str) if col.dtype == object or str(col.dtype) in ("str", "string") \
            else col.to_numpy()
    return out


def arrays_table(arrays: dict, prefix: str = "table"):
    """The DataFrame of :func:`table_arrays`."""
    import pandas as pd

    cols = [str(c) for c in arrays[f"{prefix}/columns"]]
    return pd.DataFrame({c: arrays[f"{prefix}/{i}"] for i, c in enumerate(cols)}, columns=cols)


def load_arrays(f: Path) -> dict:
    """Read every array of an ``.npz`` written by :func:`save_arrays` (no pickles)."""
    import numpy as np

    with open(f, "rb") as fh, np.load(fh, allow_pickle=False) as z:   # our handle: closed even when corrupt
        return {name: z[name] for name in z.files}
