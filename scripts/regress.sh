#!/usr/bin/env bash
# The figure regression (CI runs it after the tests): regenerate every result of the book
# in the full profile, in a fresh build folder, then compare the regenerated tables with
# the committed results/ within the tolerances stated in src/repro/regress.py. Fails on
# any notebook error or any drift out of tolerance; results/ itself is never touched.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
export PYTHONHASHSEED=0
fresh="$(mktemp -d)"
trap 'rm -rf "$fresh"' EXIT
export REPRO_BUILD="$fresh/build"
.venv/bin/python -m repro.reproduce --results-dir "$fresh/results"
.venv/bin/python -m repro.regress "$fresh/results" results
