#!/usr/bin/env bash
# Configures the one sanitizer build that scripts/test-sanitizers.sh and scripts/fuzz.sh share:
# clang, AddressSanitizer and UndefinedBehaviorSanitizer (-O1 -g, -fno-sanitize-recover=undefined:
# the first report fails), the libFuzzer coverage instrumentation (-fsanitize=fuzzer-no-link; the
# harnesses link libFuzzer), tests, fuzzers and the Python module on, benchmarks off. Prints the
# build folder (AEROM_SAN_BUILD_DIR, default build-san/).
#   dir=$(scripts/sanitizer-build.sh)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AEROM_SAN_BUILD_DIR:-$root/build-san}"
# -DEIGEN_MALLOC_ALREADY_ALIGNED=1: under ASan Eigen would switch to its own aligned allocator,
# which does not match the uninstrumented system Ceres and pagmo libraries (memory allocated there
# and freed here shows up as a heap-buffer-overflow in handmade_aligned_free).
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DAEROM_FUZZ=ON -DAEROM_BUILD_TESTS=ON -DAEROM_BUILD_BENCHMARKS=OFF -DAEROM_BUILD_PYTHON=ON >/dev/null
echo "$build"
