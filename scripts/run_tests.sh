#!/usr/bin/env bash
# Run every test (or the given pytest arguments) in the built workspace. pytest exits non-zero
# on any failure and with 5 when it collected no test, which fails here too.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
exec python -m pytest "$@"
