#!/usr/bin/env bash
# Run every benchmark (scripts/bench_*.py); each prints its tables and writes
# results/bench/<name>.json. Fails if any benchmark fails.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
status=0
for bench in scripts/bench_*.py; do
  echo "== $bench"
  python "$bench" || { echo "$bench failed" >&2; status=1; }
done
exit $status
