#!/usr/bin/env bash
# make soak: a learning session under injected faults beside an undisturbed one (scripts/soak.py;
# options after --, e.g. scripts/run_soak.sh --trials 60 --seed 1). Not a CI test: it runs
# about 25 minutes of real time.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
exec python scripts/soak.py "$@"
