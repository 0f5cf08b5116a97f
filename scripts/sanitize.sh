#!/usr/bin/env bash
# The sanitizer job: build everything with AddressSanitizer and UndefinedBehaviorSanitizer
# (RelWithDebInfo, -fno-sanitize-recover: the first report fails the test) into build-asan/ and run
# the C++ tests. The Python module test and the install test are left out (the interpreter is not
# instrumented). About 23 minutes on 2 cores, so not part of .ci/run yet.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${AEROM_ASAN_BUILD_DIR:-$root/build-asan}"
jobs="${AEROM_JOBS:-$(nproc)}"
# EIGEN_MALLOC_ALREADY_ALIGNED=1: under ASan Eigen switches to its own aligned allocator, which
# does not match the uninstrumented Ceres and pagmo libraries (memory allocated there and freed
# here shows up as a heap-buffer-overflow in handmade_aligned_free).
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAEROM_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$build" -j "$jobs"
cd "$build"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -j "$jobs" -E "python_bindings|install_consumer"
