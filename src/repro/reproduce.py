"""Run every notebook in order through papermill, promote results, build the book.

``python -m repro.reproduce`` (what ``scripts/reproduce.sh`` calls) runs the full
profile; the tests call :func:`run_notebooks` with ``profile="smoke"``. A profile is
declared in each notebook's parameters cell (its ``PROFILES`` dict), beside the values
it changes, and checked against them before anything runs.

Results are written by the notebooks into a fresh staging folder and copied into
``results/`` only when *every* notebook succeeded, so a failed run never overwrites
good results.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from . import paths

def parameters(nb_path: Path) -> tuple[dict, dict]:
    """The parameters cell of a notebook: ``(defaults, profiles)``.

    ``defaults`` maps each parameter to its full-profile value; ``profiles`` is the
    cell's ``PROFILES`` dict (profile name -> the values that profile changes).

    Raises
    ------
    ValueError
        No parameters cell, a non-literal value, or a profile that sets a parameter the
        cell does not define (a misspelt name would otherwise run silently at full size).
    """
    import ast

    import nbformat

    nb = nbformat.read(nb_path, as_version=4)
    cells = [c for c in nb.cells if c.cell_type == "code" and "parameters" in c.metadata.get("tags", [])]
    if not cells:
        raise ValueError(f"{nb_path.name}: no cell tagged 'parameters'")
    values = {}
    for node in ast.parse(cells[0].source).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            try:
                values[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError as e:
                raise ValueError(f"{nb_path.name}: parameter {node.targets[0].id} is not a literal") from e
    profiles = values.pop("PROFILES", {})
    for name, changes in profiles.items():
        unknown = sorted(set(changes) - set(values))
        if unknown:
            raise ValueError(f"{nb_path.name}: profile {name!r} sets unknown parameters {unknown} "
                             f"(the parameters are {sorted(values)})")
    return values, profiles


def profile_overrides(nb_path: Path, profile: str) -> dict:
    """What ``profile`` changes in the notebook (nothing for ``"full"``), checked by :func:`parameters`."""
    _, profiles = parameters(nb_path)
    if profile == "full":
        return {}
    if profile not in profiles:
        raise ValueError(f"{nb_path.name}: no profile {profile!r} (it has: full, {', '.join(sorted(profiles))})")
    return dict(profiles[profile])


def notebooks() -> list[Path]:
    """The book's notebooks, in reading order."""
    return sorted((paths.ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))


def _local_kernel_manager():
    """A kernel manager on local IPC sockets: nothing leaves the machine, and ipykernel does
    not print its warning about plain TCP for every notebook."""
    from jupyter_client.manager import KernelManager
    from traitlets import CaselessStrEnum

    class LocalKernelManager(KernelManager):
        transport = CaselessStrEnum(["tcp", "ipc"], default_value="ipc", config=True)

    return LocalKernelManager


def chosen_notebooks(only=None, profile: str = "full") -> dict[str, dict]:
    """``{notebook stem: parameter overrides}`` of the notebooks to run, in reading order.

    Raises
    ------
    ValueError
        An unknown notebook name in ``only``, a profile some notebook lacks, or a profile
        that sets a parameter its notebook does not have.
    """
    chosen = [nb for nb in notebooks() if not only or nb.stem in only]
    missing = sorted(set(only or ()) - {nb.stem for nb in chosen})
    if missing:
        raise ValueError(f"no notebook named {missing} (they are: {[nb.stem for nb in notebooks()]})")
    return {nb.stem: profile_overrides(nb, profile) for nb in chosen}


def run_notebooks(out_dir: Path, results_dir: Path, profile: str = "full", only=None,
                  progress: bool = True) -> dict[str, float]:
    """Execute the notebooks with papermill into ``out_dir``; return seconds per notebook.

    Raises
    ------
    papermill.PapermillExecutionError
        When a cell fails (the partly executed notebook stays in ``out_dir``).
    """
    import papermill as pm

    from .progress import QUIET_ENV

    overrides = chosen_notebooks(only, profile)          # every check before any run
    out_dir, results_dir = Path(out_dir), Path(results_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results_dir.mkdir(parents=True, exist_ok=True)
    times = {}
    before = os.environ.get(QUIET_ENV)
    os.environ[QUIET_ENV] = "1"          # the kernels inherit it: no progress bars in the book
    try:
        for stem, changes in overrides.items():
            nb = paths.ROOT / "notebooks" / f"{stem}.ipynb"
            params = {"output_dir": str(results_dir), "profile": profile, **changes}
            if progress:
                print(f"[{profile}] {nb.name} ...", flush=True)
            t = time.perf_counter()
            pm.execute_notebook(str(nb), str(out_dir / nb.name), parameters=params, cwd=str(nb.parent),
                                kernel_name="python3", progress_bar=False,
                                kernel_manager_class=_local_kernel_manager())
            times[stem] = time.perf_counter() - t
            if progress:
                print(f"[{profile}] {nb.name} done in {times[stem]:.0f} s", flush=True)
    finally:
        if before is None:
            os.environ.pop(QUIET_ENV, None)
        else:
            os.environ[QUIET_ENV] = before
    return times


def _drop_injected_parameters(nb_path: Path) -> None:
    """Leave papermill's injected-parameters cell out of the book: it repeats machine paths,
    and the chapter's own parameters cell (folded under the title) shows the settings."""
    import nbformat

    nb = nbformat.read(nb_path, as_version=4)
    for cell in nb.cells:
        tags = cell.metadata.get("tags", [])
        if "injected-parameters" in tags and "remove-cell" not in tags:
            cell.metadata["tags"] = [t for t in tags if t != "hide-cell"] + ["remove-cell"]
    nbformat.write(nb, nb_path)


def build_book(executed_dir: Path, out_dir: Path) -> Path:
    """Assemble ``book/`` with the executed notebooks and build the HTML book offline.

    Returns the path of ``index.html``.
    """
    src = Path(out_dir) / "src"
    if src.exists():
        shutil.rmtree(src)
    shutil.copytree(paths.ROOT / "book", src)
    shutil.copytree(executed_dir, src / "notebooks")
    for nb_path in (src / "notebooks").glob("*.ipynb"):
        _drop_injected_parameters(nb_path)
    if (paths.ROOT / "results").is_dir():
        shutil.copytree(paths.ROOT / "results", src / "results", dirs_exist_ok=True)
    jb = Path(sys.executable).with_name("jupyter-book")
    cmd = [str(jb), "build", str(src), "--path-output", str(out_dir), "--warningiserror", "--quiet"]
    subprocess.run(cmd, check=True)
    return Path(out_dir) / "_build" / "html" / "index.html"


def promote(staging: Path, results: Path) -> list[str]:
    """Copy every CSV/PNG of ``staging`` into ``results`` (after a fully successful run)."""
    results.mkdir(parents=True, exist_ok=True)
    copied = []
    for f in sorted(staging.iterdir()):
        if f.suffix in (".csv", ".png", ".json"):
            shutil.copy2(f, results / f.name)
            copied.append(f.name)
    return copied


def main(argv=None) -> int:
    """Full reproduction: notebooks (full profile) -> results/ -> book."""
    ap = argparse.ArgumentParser(prog="python -m repro.reproduce", description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="full", help="full (default) or a profile of the notebooks' PROFILES, e.g. smoke")
    ap.add_argument("--only", nargs="*", help="notebook stems to run (default: all)")
    ap.add_argument("--no-book", action="store_true", help="skip the book build")
    ap.add_argument("--results-dir", default=None,
                    help="promote the full profile's results here instead of results/ (CI's figure regression)")
    args = ap.parse_args(argv)
    try:
        chosen_notebooks(args.only, args.profile)          # an unknown name or profile: nothing runs
    except ValueError as e:
        print(f"reproduce: {e}", file=sys.stderr)
        return 2
    build = paths.build_dir()
    staging = build / "results-staging"
    executed = build / "executed"
    for d in (staging, executed) if not args.only else (staging,):
        if d.exists():           # a fresh output folder; --only keeps the other notebooks
            shutil.rmtree(d)
    t0 = time.perf_counter()
    try:
        times = run_notebooks(executed, staging, args.profile, args.only)
    except Exception as e:  # papermill reports the failing cell; keep results/ untouched
        print(f"reproduce: a notebook failed, results/ left as it was:\n{e}", file=sys.stderr)
        return 1
    if args.profile == "full":
        if not args.only:                  # a whole run: how long each notebook took (README, performance)
            import pandas as pd

            pd.DataFrame({"notebook": list(times), "seconds": [round(v, 1) for v in times.values()]}).to_csv(
                staging / "run_times.csv", index=False)
        target = Path(args.results_dir) if args.results_dir else paths.results_dir()
        copied = promote(staging, target)
        print(f"reproduce: updated {target}: {', '.join(copied)}")
    else:
        print(f"reproduce: smoke profile, results left in {staging}")
    if not args.no_book:
        index = build_book(executed, build / "book")
        print(f"reproduce: book built: {index}")
    total = time.perf_counter() - t0
    for k, v in times.items():
        print(f"  {k:28s} {v:7.1f} s")
    print(f"reproduce: total {total / 60:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
