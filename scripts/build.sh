#!/usr/bin/env bash
# Configures and builds aerom (Release) into build/. Used by test.sh and run-cases.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AEROM_BUILD_DIR:-$root/build}"
jobs="${AEROM_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="${AEROM_BUILD_TYPE:-Release}" >/dev/null
cmake --build "$build" -j "$jobs"
