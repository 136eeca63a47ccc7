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
echo "setup: installing environment.txt into .venv (first time: a few minutes)"
.venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip
.venv/bin/python -m pip install -q --disable-pip-version-check -r environment.txt
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -e .
.venv/bin/python -m ipykernel install --sys-prefix --name python3 >/dev/null
echo "$want" > "$stamp"
echo "setup: environment ready"
