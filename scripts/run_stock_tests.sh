#!/usr/bin/env bash
# The core tests (every package test that needs no ROS, listed by scripts/core_tests.py) under
# Ubuntu 24.04's stock stack: Python 3.12 and the versions pinned in constraints-noble.txt, in a
# venv of their own (.venv-noble, made once and updated only when the pins or the interpreter
# change), with PYTHONPATH on the package sources and no rclpy anywhere. Extra arguments go to
# pytest. The interpreter: $NOBLE_PYTHON, else pyenv's newest 3.12, else python3.12 on PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv-noble
stamp=$venv/.installed

python=
for candidate in ${NOBLE_PYTHON:-} $(ls -d /root/.pyenv/versions/3.12*/bin/python3.12 2>/dev/null \
    | sort -rV) python3.12; do
  if "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' 2>/dev/null; then
    python=$candidate
    break
  fi
done
if [ -z "$python" ]; then
  echo 'stock tests: no Python 3.12 found (set NOBLE_PYTHON to one)' >&2
  exit 1
fi

# What the venv must hold; the stamp keeps what it was made with, so a second run does nothing.
packages='numpy scipy opencv-python-headless matplotlib PyYAML pyserial rosbags pytest'
want=$(printf '%s\n%s\n' "$python" "$packages"; cat constraints-noble.txt)
if [ "$(head -n 1 "$stamp" 2>/dev/null)" != "$python" ]; then
  echo "stock tests: creating $venv with $python"
  rm -rf "$venv"
  "$python" -m venv "$venv"
fi
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo 'stock tests: installing constraints-noble.txt into it (minutes, once)'
  # shellcheck disable=SC2086 # the package names are words
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    -c constraints-noble.txt $packages
  printf '%s\n' "$want" > "$stamp"
fi

if "$venv/bin/python" -c 'import rclpy' 2>/dev/null; then
  echo "stock tests: $venv must not hold rclpy" >&2
  exit 1
fi
mapfile -t files < <("$venv/bin/python" scripts/core_tests.py)
mapfile -t deselected < <("$venv/bin/python" scripts/core_tests.py --deselect)
excluded=$("$venv/bin/python" scripts/core_tests.py --excluded | wc -l)
echo "stock tests: $("$venv/bin/python" -c 'import sys, numpy, scipy, cv2, matplotlib, yaml
print(f"Python {sys.version.split()[0]}, numpy {numpy.__version__}, scipy {scipy.__version__},",
      f"OpenCV {cv2.__version__}, matplotlib {matplotlib.__version__}, PyYAML {yaml.__version__}")')"
echo "stock tests: ${#files[@]} core test files; $excluded that need ROS and" \
  "${#deselected[@]} test(s) that need the colcon build left out" \
  "(scripts/core_tests.py --excluded and --deselect name them)"
pythonpath=$(printf '%s:' "$PWD"/src/*/ | sed 's/:$//')
# Bytecode and caches stay out of the tree the main suite builds from.
set +e
PYTHONPATH=$pythonpath PYTHONDONTWRITEBYTECODE=1 MPLBACKEND=Agg \
  "$venv/bin/python" -m pytest -p no:cacheprovider "${files[@]}" \
  "${deselected[@]/#/--deselect=}" "$@" | tee "$venv/last-run.txt"
status=${PIPESTATUS[0]}
set -e
summary=$(tail -n 1 "$venv/last-run.txt" | tr -d '=' | xargs)
echo "stock tests: ran $summary under the stock stack"
exit "$status"
