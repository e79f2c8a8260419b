#!/usr/bin/env bash
# Build every package of src/ with colcon into install/, with the per-package settings of
# colcon.meta. Extra arguments go to `colcon build` (for example --packages-select dock_sim).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=$PWD/.venv
export PATH=$venv/bin:$PATH VIRTUAL_ENV=$venv
# The venv is the underlay: it holds the ROS packages the wheels installed.
export AMENT_PREFIX_PATH=$venv CMAKE_PREFIX_PATH=$venv
echo 'setup: colcon build'
# colcon warns that the venv has no local_setup files: true, and harmless for a wheel underlay.
# With PYTHONDONTWRITEBYTECODE set (as in some shells and CI images) setuptools prints
# 'byte-compiling is disabled, skipping' on stderr for every Python package, and colcon then
# reports "N packages had stderr output" after a build that succeeded: build without it.
env -u PYTHONDONTWRITEBYTECODE \
  colcon --log-base log build --base-paths src --build-base build --install-base install \
  --metas colcon.meta --event-handlers console_cohesion- summary+ status- "$@" 2>&1 \
  | { grep -v "doesn't contain any 'local_setup" || true; }
