#!/usr/bin/env bash
# The README's first quick-start command: builds cavern and runs one shipped scenario.
#   bash ci/quickstart.sh [SCENARIO.json]   (default scenarios/waypoints_quadrotor.json)
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/build.sh
scenario=${1:-scenarios/waypoints_quadrotor.json}
./build/bin/cavern run "$scenario"
