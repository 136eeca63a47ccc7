#!/usr/bin/env bash
# Reproduce everything: set up the environment when missing, run every notebook in order
# in the full profile (papermill), update results/ only when all of them succeeded, and
# build the book into build/book/_build/html.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
export PYTHONHASHSEED=0
exec .venv/bin/python -m repro.reproduce "$@"
