#!/usr/bin/env bash
# One command for the tests: set-up, build, run every test (ctest).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
build="${AEROM_BUILD_DIR:-$root/build}"
cd "$build"
ctest --output-on-failure -j "${AEROM_JOBS:-$(nproc)}"
