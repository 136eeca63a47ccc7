#!/usr/bin/env bash
# The figure regression (CI runs it beside the tests): regenerate every result of the book
# in the full profile, in a fresh build folder, then compare the regenerated tables with
# the committed results/ within the tolerances stated in src/repro/regress.py. Fails on
# any notebook error or any drift out of tolerance; results/ itself is never touched.
# Arguments go to repro.reproduce (CI passes --no-book: its book checks build the book).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh
export PYTHONHASHSEED=0
fresh="$(mktemp -d)"
trap 'rm -rf "$fresh"' EXIT
export REPRO_BUILD="$fresh/build"
keep="$root/build/regress"      # the regenerated tables and executed notebooks stay here for a look afterwards
mkdir -p "$keep"
rm -rf "$keep/results" "$keep/executed"
rc=0
.venv/bin/python -m repro.reproduce --results-dir "$fresh/results" "$@" || rc=$?   # e.g. --no-book
[ -d "$fresh/results" ] && cp -r "$fresh/results" "$keep/results"
[ -d "$REPRO_BUILD/executed" ] && cp -r "$REPRO_BUILD/executed" "$keep/executed"
if [ "$rc" -ne 0 ]; then
  echo "regress: the full reproduction failed (exit $rc)" >&2
  exit "$rc"
fi
.venv/bin/python -m repro.regress "$fresh/results" results
