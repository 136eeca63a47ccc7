"""Run every notebook in order through papermill, promote results, build the book.

``python -m repro.reproduce`` (what ``scripts/reproduce.sh`` calls) runs the full
profile; the tests call :func:`run_notebooks` with ``profile="smoke"``.

Results are written by the notebooks into a fresh staging folder and copied into
``results/`` only when *every* notebook succeeded, so a failed run never overwrites
good results.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

from . import paths

SMOKE = {
    "01_scans": {"n_scenes": 2, "n_objects": 4},
    "02_segmentation": {"n_test_scenes": 2, "n_tune_scenes": 1, "sweep_t_d": [0.015], "sweep_t_n": [35],
                        "sweep_merge_ratio": [0.6], "sweep_boundary_angle": [20],
                        "sweep_lone_knn": [8]},
    "03_network": {"n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1},
    "04_approximation": {"n_test_scenes": 2, "figure_scenes": 1, "n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1},
    "05_grasp_rules": {"figure_scenes": 1, "n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1},
    "06_approximation_experiment": {"n_test_scenes": 1, "n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1,
                                    "n_curvature_scenes": 4, "n_ablation_train_scenes": 2, "n_ablation_val_scenes": 1,
                                    "ablation_epochs": 1, "ablation_grid_sizes": [20], "ablation_train_sizes": [2]},
    "07_grasping_experiment": {"n_per_primitive": 1, "n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1},
    "08_everyday_objects": {"n_scenes": 1, "scales": [1.0], "n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1, "n_curvature_scenes": 4,
                            "n_grasp_trials": 1},
    "90_performance": {"n_bench": 3, "n_grasp_trials": 1, "n_train_scenes": 4, "n_val_scenes": 2, "epochs": 1},
}
"""Per-notebook parameter overrides of the ``smoke`` profile (a minute or two in all)."""


def notebooks() -> list[Path]:
    """The book's notebooks, in reading order."""
    return sorted((paths.ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))


def run_notebooks(out_dir: Path, results_dir: Path, profile: str = "full", only=None,
                  progress: bool = True) -> dict[str, float]:
    """Execute the notebooks with papermill into ``out_dir``; return seconds per notebook.

    Raises
    ------
    papermill.PapermillExecutionError
        When a cell fails (the partly executed notebook stays in ``out_dir``).
    """
    import papermill as pm

    if profile not in ("full", "smoke"):
        raise ValueError(f"profile must be 'full' or 'smoke', got {profile!r}")
    out_dir, results_dir = Path(out_dir), Path(results_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results_dir.mkdir(parents=True, exist_ok=True)
    times = {}
    for nb in notebooks():
        if only and nb.stem not in only:
            continue
        params = {"output_dir": str(results_dir), "profile": profile}
        if profile == "smoke":
            params.update(SMOKE.get(nb.stem, {}))
        if progress:
            print(f"[{profile}] {nb.name} ...", flush=True)
        t = time.perf_counter()
        pm.execute_notebook(str(nb), str(out_dir / nb.name), parameters=params, cwd=str(nb.parent),
                            kernel_name="python3", progress_bar=False)
        times[nb.stem] = time.perf_counter() - t
        if progress:
            print(f"[{profile}] {nb.name} done in {times[nb.stem]:.0f} s", flush=True)
    return times


def _fold_injected_parameters(nb_path: Path) -> None:
    """Fold papermill's injected-parameters cell in the book (it repeats machine paths)."""
    import nbformat

    nb = nbformat.read(nb_path, as_version=4)
    for cell in nb.cells:
        tags = cell.metadata.get("tags", [])
        if "injected-parameters" in tags and "hide-cell" not in tags:
            cell.metadata["tags"] = tags + ["hide-cell"]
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
        _fold_injected_parameters(nb_path)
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
    ap.add_argument("--profile", choices=("full", "smoke"), default="full")
    ap.add_argument("--only", nargs="*", help="notebook stems to run (default: all)")
    ap.add_argument("--no-book", action="store_true", help="skip the book build")
    ap.add_argument("--results-dir", default=None,
                    help="promote the full profile's results here instead of results/ (CI's figure regression)")
    args = ap.parse_args(argv)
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
