#!/usr/bin/env bash
# make demo: the simulated graph learning to dock online (see scripts/demo.py for options).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
exec python scripts/demo.py "$@"
