#!/usr/bin/env bash
# Installs the SDK into a temporary prefix, builds examples/out_of_tree_filter against it with
# find_package(cavern), and checks that the installed cavern finds and runs the new plugin.
set -euo pipefail
build_dir=$1
src_dir=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" >/dev/null
cmake -S "$src_dir/examples/out_of_tree_filter" -B "$tmp/b" -G Ninja \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$tmp/b" >/dev/null
test -f "$tmp/b/speed_limit.so"
# Only the entry symbol is exported.
exported=$(nm -D --defined-only "$tmp/b/speed_limit.so" | awk '$2 == "T" {print $3}')
[ "$exported" = "cavern_plugin_entry" ] || { echo "exports: $exported"; exit 1; }
list=$(CAVERN_PLUGIN_PATH="$tmp/b" "$tmp/prefix/bin/cavern" plugins)
echo "$list" | grep -q "filter   speed_limit 1.0.0" || { echo "$list"; exit 1; }
# The installed command also finds its own installed plugins.
echo "$list" | grep -q "vehicle  point_mass" || { echo "$list"; exit 1; }
cat > "$tmp/s.json" <<JSON
{ "name": "oot", "duration_s": 3,
  "vehicle": {"plugin": "point_mass", "params": {}},
  "planner": {"plugin": "constant_velocity", "params": {"velocity_mps": [4, 0, 0]}},
  "filters": [{"plugin": "speed_limit", "params": {"max_speed_mps": 1.5}}],
  "plugin_path": ["$tmp/b"] }
JSON
"$tmp/prefix/bin/cavern" run --quiet "$tmp/s.json" --out "$tmp/run"
python3 - "$tmp/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert 1.4 < s["max_speed_mps"] <= 1.5 + 1e-6, s["max_speed_mps"]
print("out-of-tree plugin: max speed", s["max_speed_mps"])
PY
