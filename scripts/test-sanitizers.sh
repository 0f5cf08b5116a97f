#!/usr/bin/env bash
# The sanitizer job: the ASan + UBSan build of scripts/sanitizer-build.sh (build-san/), then the
# whole ctest suite in it, the Python tests included. The same build serves scripts/fuzz.sh, so CI
# compiles aerom with sanitizers once. Left out: install_consumer (it installs aerom and compiles
# a consumer against it; nothing sanitizer-specific) and the slowest plans under the sanitizers,
# which run the same code as the others (about 100 s, 44 s, 39 s and 200 s of the job's tests:
# the two end-effector plans of test_planning, which the fast Refine tests cover, plot_case, and
# the collision example's plan, whose code the Collision and Refine.CollisionWindow... tests run;
# the collision accuracy check's plan, twice as long as the example's (4.6 s against 2.3 s without
# sanitizers), goes with it: its rows are those tests', its continuation the other accuracy-check
# tests'), and independent_physics (39 s: three plans and six simulations by the CLI, whose code the
# others run; what it checks, the physics of the written files, does not depend on the build), and
# CliTest.SensitivitiesDoNotDependOnWhatTheHeapHeld (240 s: six sensitivity runs; what it varies,
# glibc's MALLOC_PERTURB_ fill, ASan's own allocator ignores, so there it repeats one solve six
# times; the sensitivity code runs under the sanitizers in the other CliTest.Sensitivity... tests).
#   scripts/test-sanitizers.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="${AEROM_JOBS:-$(nproc)}"
"$root/scripts/setup.sh"
build="$("$root/scripts/sanitizer-build.sh")"
cmake --build "$build" -j "$jobs"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
cd "$build"
slow="Planning.EndEffectorTarget(IsMet|OutOfReach)|Planning.Collision(ExampleKeepsItsMarginAtDenseSampling|AccuracyCheckRefinesTheWindowsUntilTheDenseCheckHolds)|plot_case|independent_physics|CliTest.SensitivitiesDoNotDependOnWhatTheHeapHeld"
ctest --output-on-failure -j "$jobs" -E "python_|install_consumer|$slow"
# The Python module is instrumented, the interpreter is not: the ASan runtime is preloaded (it has
# to come first), Python's own allocator is set aside so ASan sees every allocation, and leak
# checking is off (the interpreter keeps objects alive at exit by design). python_view is left
# out: the preload would reach Chromium and ffmpeg; the bindings it uses are in python_bindings.
asan_runtime="$(clang++ -print-file-name=libclang_rt.asan-x86_64.so)"
[ -f "$asan_runtime" ] || { echo "test-sanitizers.sh: no ASan runtime at $asan_runtime" >&2; exit 1; }
LD_PRELOAD="$asan_runtime" PYTHONMALLOC=malloc ASAN_OPTIONS="detect_leaks=0:abort_on_error=1" \
  ctest --output-on-failure -j "$jobs" -R "python_(bindings|sweep)"
