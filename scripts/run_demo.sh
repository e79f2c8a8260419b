#!/usr/bin/env bash
# make demo: the simulated graph learning to dock online. Options go to scripts/demo.py
# (make demo ARGS='--algorithm lspi --seed 3'); --help lists them, with their defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
case " $* " in
  # The options are listed without the built workspace, so --help works before make setup.
  *' -h '* | *' --help '*) exec python3 scripts/demo.py --help ;;
esac
source scripts/env.sh
exec python scripts/demo.py "$@"
