#!/usr/bin/env bash
# Fuzzing: builds the libFuzzer harnesses (fuzz/) in the ASan + UBSan build of
# scripts/sanitizer-build.sh (build-san/, shared with scripts/test-sanitizers.sh), then runs each
# for SECONDS (default 60), AEROM_JOBS of them at a time (default: the cores), on a working corpus seeded from examples/ and tests/data/ (kept in
# build-san/corpus/, so later runs go on from there). A crash, leak or sanitizer report stops the
# harness and its input is saved under build-san/artifacts/; minimize it into tests/data/bad/
# with the message it should give. Prints the executions per harness; exits non-zero on a finding.
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
case "$seconds" in ''|*[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$seconds'" >&2; exit 2;; esac
jobs="${AEROM_JOBS:-$(nproc)}"
"$root/scripts/setup.sh"
build="$("$root/scripts/sanitizer-build.sh")"
cmake --build "$build" -j "$jobs" --target fuzz_urdf fuzz_case_file fuzz_trajectory fuzz_states_csv
seed() {  # seed NAME FILES...: copy the seed inputs into the working corpus
  local dir="$build/corpus/$1"; shift
  mkdir -p "$dir"
  for f in "$@"; do [ -f "$f" ] && cp -n "$f" "$dir/seed_$(basename "$f")"; done
}
seed fuzz_urdf "$root"/examples/robots/*.urdf "$root"/tests/data/bad/*.urdf
seed fuzz_case_file "$root"/examples/*.yaml "$root"/tests/data/bad/*.yaml
seed fuzz_trajectory "$root"/examples/trajectories/*.json "$root"/tests/data/bad/*.json
seed fuzz_states_csv "$root"/tests/data/bad/*.csv
printf 'q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6\n0,0,0,0,0,0,0.1,0.2,0.3,0.4,0.5,0.6\n' > "$build/corpus/fuzz_states_csv/seed_states.csv"
mkdir -p "$build/artifacts"
status=0
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1"
export LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# One harness: its run, then its report into $build/$h.result (its last line "clean" or "FINDING").
run_harness() {
  local h=$1 log="$build/$1.log" out="$build/$1.result" result first execs
  if "$build/fuzz/$h" "$build/corpus/$h" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
      -print_final_stats=1 -artifact_prefix="$build/artifacts/$h-" >"$log" 2>&1; then
    result="clean"
  else
    result="FINDING (see $log and $build/artifacts/)"
    # The report, so that a CI log holding only this script's output still shows it: its first
    # 40 lines (the error and the top of the stack), then the log's last 12 (the input's path and,
    # for a short input, its Base64).
    first=$(grep -n -m1 -E '==[0-9]+==ERROR|ERROR: libFuzzer|runtime error|^SUMMARY' "$log" | cut -d: -f1 || true)
    { echo "fuzz: $h: the report in $log:"
      { sed -n "${first:-1},$(( ${first:-1} + 39 ))p" "$log"; echo "..."; tail -n 12 "$log"; } | cut -c1-300 | sed 's/^/  | /'
    } >"$out"
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  echo "fuzz: $h: $execs executions in ${seconds} s, corpus $(ls "$build/corpus/$h" | wc -l) inputs: $result" >>"$out"
}
# Each harness is one process on one core: they run $jobs at a time, each for its full SECONDS,
# and report in a fixed order.
harnesses=(fuzz_urdf fuzz_case_file fuzz_trajectory fuzz_states_csv)
for h in "${harnesses[@]}"; do rm -f "$build/$h.result"; done
running=0
for h in "${harnesses[@]}"; do
  run_harness "$h" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
done
wait
for h in "${harnesses[@]}"; do
  if [ -f "$build/$h.result" ]; then cat "$build/$h.result"; else echo "fuzz: $h: no report (the harness's shell failed)"; status=1; fi
  grep -q ': FINDING' "$build/$h.result" 2>/dev/null && status=1
done
exit $status
