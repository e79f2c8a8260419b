#!/usr/bin/env bash
# Foxglove Studio for tests/test_foxglove_app.py: the npm packages of tests/foxglove_app, at the
# versions its package-lock.json pins. Without npm the test is skipped and says so; it also
# needs Chromium (Debian: apt-get install chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v npm > /dev/null; then
  echo 'setup: no npm here, so the Foxglove app test will be skipped (Debian: apt-get install npm)'
  exit 0
fi
echo 'setup: installing Foxglove Studio for the layout test (npm ci in tests/foxglove_app)'
npm ci --prefix tests/foxglove_app --no-audit --no-fund --loglevel=error
touch tests/foxglove_app/node_modules/.installed  # make's stamp: done for this package-lock.json
if ! command -v chromium > /dev/null; then
  echo 'setup: no chromium here, so the Foxglove app test will be skipped (Debian: apt-get install chromium)'
fi
