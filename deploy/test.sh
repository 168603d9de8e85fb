#!/usr/bin/env bash
# Installs what is missing, builds Release and runs every test; non-zero on any failure.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/deploy/setup.sh"
"$here/deploy/build.sh"
cd "${COCARRY_BUILD_DIR:-$here/build}"
ctest --output-on-failure -j "${COCARRY_JOBS:-$(nproc)}" --timeout 600 "$@"
