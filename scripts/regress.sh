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
keep="$root/build/regress-results"      # the regenerated tables stay here for a look afterwards
mkdir -p "$root/build"
rm -rf "$keep"
rc=0
.venv/bin/python -m repro.reproduce --results-dir "$fresh/results" || rc=$?
[ -d "$fresh/results" ] && cp -r "$fresh/results" "$keep"
if [ "$rc" -ne 0 ]; then
  echo "regress: the full reproduction failed (exit $rc)" >&2
  exit "$rc"
fi
.venv/bin/python -m repro.regress "$fresh/results" results
