"""Where things live: the repository root, the build/cache folder, results and data.

Paths are resolved from this file (the package sits in ``src/repro`` of the repository),
never from the working directory. ``REPRO_BUILD`` overrides the build folder.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
"""The repository root."""


def build_dir() -> Path:
    """Folder for generated data, caches and executed notebooks (git-ignored)."""
    return Path(os.environ.get("REPRO_BUILD", ROOT / "build"))


def results_dir() -> Path:
    """The committed results (each figure's CSV and PNG): the CI reference."""
    return ROOT / "results"


def data_dir() -> Path:
    """Real data shipped with the project (scans, meshes) with attribution."""
    return ROOT / "data"
