#!/usr/bin/env bash
# Create the virtual environment with every pinned dependency, then let the ROS wheels' CMake
# files find this interpreter's headers (see scripts/fix_cmake_paths.py).
set -euo pipefail
venv=${1:-.venv}
cd "$(dirname "$0")/.."

if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating $venv"
  python3 -m venv "$venv"
fi
echo 'setup: installing the pinned dependencies (a minute on a new machine)'
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  -r requirements.txt -c constraints.txt
"$venv/bin/python" scripts/fix_cmake_paths.py
