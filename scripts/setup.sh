#!/usr/bin/env bash
# Create (or refresh) the project's environment in .venv. Safe to run again: it only
# reinstalls when environment.txt or pyproject.toml changed since the last run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

# open3d's wheel links against the system library libusb-1.0 (Debian: libusb-1.0-0).
if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1\.0\.so\.0'; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing the system library libusb-1.0 (Debian package libusb-1.0-0) for open3d"
    apt-get install -y -q libusb-1.0-0 >/dev/null 2>&1 \
      || { apt-get update -q >/dev/null && apt-get install -y -q libusb-1.0-0 >/dev/null; } \
      || { echo "setup: could not install libusb-1.0-0 with apt-get; install the Debian package libusb-1.0-0 and rerun" >&2; exit 1; }
  else
    echo "setup: open3d needs the system library libusb-1.0: install the Debian package libusb-1.0-0 (as root: apt-get install libusb-1.0-0) and rerun" >&2
    exit 1
  fi
fi

py="${PYTHON:-}"
if [ -z "$py" ]; then
  for c in python3.11 python3; do
    if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then py="$c"; break; fi
  done
fi
[ -n "$py" ] || { echo "setup: Python 3.11 is needed (torch 2.13.0's CPU wheel on these machines is for 3.11); set PYTHON=/path/to/python3.11" >&2; exit 1; }

stamp=".venv/.repro-setup"
want="$(cat environment.txt pyproject.toml | sha256sum | cut -d' ' -f1)"
if [ -x .venv/bin/python ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $py"
  "$py" -m venv .venv
fi
# pip warns once per package about the machine's unused local index folders ("Location
# ... is ignored"); those lines are dropped, everything else (errors included) shows.
quiet_pip() {
  .venv/bin/python -m pip "$@" -q --disable-pip-version-check 2>&1 \
    | { grep -v "is ignored: it is neither a file nor a directory" || true; }
}
echo "setup: upgrading pip in .venv"
quiet_pip install --upgrade pip
echo "setup: installing the pinned packages of environment.txt (first time: a few minutes)"
# --no-compile: pip would byte-compile all ~17,000 Python files of the packages (over a minute
# on a slow 2-core machine); Python compiles the few thousand the project imports on first use.
quiet_pip install --no-compile -r environment.txt
echo "setup: installing the project itself (editable: src/repro)"
quiet_pip install --no-deps -e .
echo "setup: registering the Jupyter kernel 'python3' of .venv"
.venv/bin/python -m ipykernel install --sys-prefix --name python3 >/dev/null
echo "$want" > "$stamp"
echo "setup: environment ready"
