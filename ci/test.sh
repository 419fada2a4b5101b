#!/usr/bin/env bash
# The README's test command: builds cavern, runs the whole test suite (GoogleTest through
# ctest; tests labelled "slow" are left out unless CAVERN_SLOW_TESTS=1), then three campaign
# gates, each printing its comparison table: filters_ci (ci/expectations.json), filters_seeds
# (ci/expectations_seeds.json) and explore_ci (ci/expectations_explore.json).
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
# Issue 4's seeds 1-20 claim (robust backup vs passthrough) and the end-to-end exploration gate.
rm -rf build/filters_seeds build/explore_ci
./build/bin/cavern compare scenarios/campaigns/filters_seeds.json --out build/filters_seeds \
  --jobs "$jobs" --no-progress --check ci/expectations_seeds.json
./build/bin/cavern compare scenarios/campaigns/explore_ci.json --out build/explore_ci \
  --jobs "$jobs" --no-progress --check ci/expectations_explore.json
echo "cavern: everything, with the three campaign gates, took $(( $(date +%s) - start )) s"
