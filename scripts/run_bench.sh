#!/usr/bin/env bash
# Run the benchmarks (scripts/bench_*.py); each prints its tables and writes
# results/bench/<name>.json. With no argument: every benchmark except the real-time learning
# sessions of bench_reset_graph.py, which take hours (each session is up to 2 h of robot time
# at real time) and run only when named: `make bench ARGS=reset_graph`. Arguments name the
# benchmarks to run (`learning perception`, the part after bench_). Prints each one's wall
# time; fails if any benchmark fails.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
LONG=(reset_graph)
all=()
for bench in scripts/bench_*.py; do
  name=${bench#scripts/bench_}
  all+=("${name%.py}")
done
if (($#)); then
  names=("$@")
else
  names=()
  for name in "${all[@]}"; do
    if [[ " ${LONG[*]} " == *" $name "* ]]; then
      echo "== skipping scripts/bench_$name.py (hours of real-time sessions): make bench ARGS=$name"
    else
      names+=("$name")
    fi
  done
fi
status=0
for name in "${names[@]}"; do
  bench=scripts/bench_$name.py
  if [[ ! -f $bench ]]; then
    echo "no benchmark $bench; the benchmarks are: ${all[*]}" >&2
    status=1
    continue
  fi
  echo "== $bench"
  start=$SECONDS
  python "$bench" || { echo "$bench failed" >&2; status=1; }
  echo "== $bench: $((SECONDS - start)) s"
done
exit $status
