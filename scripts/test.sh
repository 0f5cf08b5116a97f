#!/usr/bin/env bash
# One command for the tests: set-up, build, run every test (ctest); then the same tests in the
# ASan + UBSan build (scripts/test-sanitizers.sh; AEROM_SANITIZERS=0 skips it), the parallel plans
# under ThreadSanitizer (scripts/test-threads.sh; AEROM_THREADS_CHECK=0 skips it), then the fuzzers
# in the ASan build for AEROM_FUZZ_SECONDS each (default 60; 0 skips them; scripts/fuzz.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
build="${AEROM_BUILD_DIR:-$root/build}"
# MALLOC_PERTURB_: glibc fills every allocation with a byte pattern (and freed memory with another),
# so a result that reads memory nobody wrote fails here rather than now and then. AddressSanitizer,
# below, does not look for such reads; this found SUNDIALS 6.4's unset quadrature-sensitivity history
# under Adams (integrators/include/aerom/integrators/cvode_support.hpp).
(cd "$build" && MALLOC_PERTURB_=165 ctest --output-on-failure -j "${AEROM_JOBS:-$(nproc)}")
if [ "${AEROM_SANITIZERS:-1}" != "0" ]; then
  "$root/scripts/test-sanitizers.sh"
fi
if [ "${AEROM_THREADS_CHECK:-1}" != "0" ]; then
  "$root/scripts/test-threads.sh"
fi
fuzz_seconds="${AEROM_FUZZ_SECONDS:-60}"
if [ "$fuzz_seconds" != "0" ]; then
  "$root/scripts/fuzz.sh" "$fuzz_seconds"
fi
