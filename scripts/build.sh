#!/usr/bin/env bash
# Configures and builds aerom (Release) into build/: every target, or only the ones named
# (scripts/build.sh aerom aerom_python). Used by test.sh (everything) and run-cases.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AEROM_BUILD_DIR:-$root/build}"
jobs="${AEROM_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="${AEROM_BUILD_TYPE:-Release}" >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j "$jobs" "${targets[@]}"
