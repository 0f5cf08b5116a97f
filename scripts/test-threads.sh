#!/usr/bin/env bash
# The data-race check: builds `aerom` with ThreadSanitizer (clang, build-tsan/), then plans every
# example on 2 threads (the search's batches and the refine's starts run in parallel, and a thread
# whose start is done continues the winner while the others run) and case 2 with every search
# algorithm, and fails on the first race TSan reports. scripts/test.sh (CI) runs it after the
# sanitizer job; the build and the 19 plans take about 3.5 minutes on 2 cores.
#   scripts/test-threads.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AEROM_TSAN_BUILD_DIR:-$root/build-tsan}"
jobs="${AEROM_JOBS:-$(nproc)}"
"$root/scripts/setup.sh"
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=thread"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=thread" -DAEROM_BUILD_TESTS=OFF \
  -DAEROM_BUILD_BENCHMARKS=OFF -DAEROM_BUILD_PYTHON=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target aerom
# A report ends the run with exit code 66, told apart from the planner's own exit codes.
export TSAN_OPTIONS="halt_on_error=1:exitcode=66"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
plan() {
  local label="$1"
  shift
  local rc=0
  "$build/apps/aerom" plan "$@" --threads 2 --quiet --out "$out/plan" >"$out/log" 2>&1 || rc=$?
  if [ "$rc" -ne 0 ]; then
    cat "$out/log" >&2
    echo "test-threads.sh: $label: exit $rc$([ "$rc" -eq 66 ] && echo ' (a data race, above)')" >&2
    exit 1
  fi
  echo "$label: no race"
}
for c in "$root"/examples/*.yaml; do
  plan "$(basename "$c" .yaml)" "$c"
done
for a in pso ga pagmo-pso pagmo-pso-gen pagmo-sga pagmo-de pagmo-sade pagmo-cmaes; do
  plan "case2 --algorithm $a" "$root/examples/case2.yaml" --algorithm "$a"
done
