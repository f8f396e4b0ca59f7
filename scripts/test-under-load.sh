#!/usr/bin/env bash
# The flakiness check: the whole suite (make test's pytest session, the
# emulated RCX's tests too) RUNS times in a row (default 5) while a CPU
# burner spins on every core; stops at the first red run. Usage:
#   scripts/test-under-load.sh [RUNS]     (or: make test-load)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
make -s firmware lint
.venv/bin/python -m tests.rcx_emu check
burners=()
for _ in $(seq "$(nproc)"); do
  (while :; do :; done) &
  burners+=($!)
done
trap 'kill "${burners[@]}" 2>/dev/null || true' EXIT
echo "$(nproc) burners spinning"
for i in $(seq "$runs"); do
  start=$(date +%s)
  BRICKRL_TEST_RCX=1 .venv/bin/python -m pytest -q -n "${TEST_WORKERS:-8}" --dist loadgroup -p no:cacheprovider
  echo "run $i of $runs under load: green in $(( $(date +%s) - start )) s"
done
