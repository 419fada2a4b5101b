#!/usr/bin/env bash
# The README's test command: builds cavern and runs the whole test suite (GoogleTest through
# ctest; tests labelled "slow" are left out unless CAVERN_SLOW_TESTS=1).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash ci/build.sh
jobs=$(nproc 2>/dev/null || echo 2)
exclude=(-LE slow)
[ "${CAVERN_SLOW_TESTS:-0}" = 1 ] && exclude=()
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 900 "${exclude[@]}"
echo "cavern: build and tests took $(( $(date +%s) - start )) s"
