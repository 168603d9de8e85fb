#!/usr/bin/env bash
# Installs what is missing, builds Release and serves the embedded default world on
# http://127.0.0.1:8080. Extra arguments go to `cocarry serve`.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/deploy/setup.sh"
"$here/deploy/build.sh"
exec "${COCARRY_BUILD_DIR:-$here/build}/bin/cocarry" serve --web "$here/web" --data "${COCARRY_DATA:-$here/build/data}" "$@"
