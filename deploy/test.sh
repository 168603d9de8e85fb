#!/usr/bin/env bash
# Installs what is missing, builds Release and runs every test; non-zero on any failure.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/deploy/setup.sh"
"$here/deploy/build.sh"
cd "${COCARRY_BUILD_DIR:-$here/build}"
# One resource "core" per job: every test takes one, except those that mostly wait on the
# wall clock (tests/CMakeLists.txt, WAITS), which run in the extra job beside them.
jobs="${COCARRY_JOBS:-$(nproc)}"
printf '{"version": {"major": 1, "minor": 0}, "local": [{"cores": [{"id": "0", "slots": %d}]}]}\n' \
  "$jobs" > ctest_resources.json
ctest --output-on-failure -j "$((jobs + 1))" --resource-spec-file ctest_resources.json --timeout 600 "$@"
