#!/usr/bin/env bash
# The test command: set up the environment when missing, then run every test (unit tests,
# every notebook through papermill in the smoke profile, the offline book build).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
export PYTHONHASHSEED=0
exec .venv/bin/python -m pytest "$@"
