#!/usr/bin/env bash
# The README's test command: builds cavern, runs the whole test suite (GoogleTest through
# ctest; tests labelled "slow" are left out unless CAVERN_SLOW_TESTS=1), then the filters_ci
# campaign, printing its comparison table and gating on ci/expectations.json.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash ci/build.sh
jobs=$(nproc 2>/dev/null || echo 2)
exclude=(-LE slow)
[ "${CAVERN_SLOW_TESTS:-0}" = 1 ] && exclude=()
ctest --test-dir build --output-on-failure -j"$jobs" --timeout 900 "${exclude[@]}"
echo "cavern: unit and integration tests took $(( $(date +%s) - start )) s"
# The campaign gate: every filter variant on the short safety scenarios (a fresh folder each time).
rm -rf build/filters_ci
./build/bin/cavern compare scenarios/campaigns/filters_ci.json --out build/filters_ci \
  --jobs "$jobs" --no-progress --check ci/expectations.json
echo "cavern: build, tests and the filters_ci gate took $(( $(date +%s) - start )) s"
