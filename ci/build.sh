#!/usr/bin/env bash
# Installs the Debian packages cavern needs (if missing), configures and builds it in build/.
# Warnings are errors when CI is set. Used by both README quick-start commands.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/install-deps.sh
werror=OFF
[ -n "${CI:-}" ] && werror=ON
jobs=$(nproc 2>/dev/null || echo 2)
cmake --preset release -DCAVERN_WERROR=$werror -DCAVERN_SKIP= >/dev/null
cmake --build build -j"$jobs"
