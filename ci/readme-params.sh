#!/bin/bash
# Rewrites the README's parameter reference (between the two "cavern plugins --markdown"
# markers) from the built plugins: bash ci/readme-params.sh [BUILD_DIR, default build].
# The test PluginLoader.TheReadmeParameterReferenceIsWhatThePluginsSay fails when it is stale.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build}/bin/cavern"
tmp="$(mktemp)"
trap 'rm -f "$tmp"' EXIT
CAVERN_PLUGIN_PATH= "$bin" plugins --markdown > "$tmp"
python3 - "$tmp" <<'PY'
import sys
begin, end = "<!-- cavern plugins --markdown: begin -->", "<!-- cavern plugins --markdown: end -->"
text = open("README.md").read()
if text.count(begin) != 1 or text.count(end) != 1:
    sys.exit("README.md: expected one line each of " + begin + " and " + end)
head, rest = text.split(begin)
_, tail = rest.split(end)
open("README.md.new", "w").write(head + begin + "\n" + open(sys.argv[1]).read() + "\n" + end + tail)
PY
mv README.md.new README.md
