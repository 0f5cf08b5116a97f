#!/usr/bin/env bash
# A Dask scheduler and N workers on 127.0.0.1, for trying aerom.sweep on a cluster on one machine:
#   scripts/dask-local-cluster.sh 2          # prints the address; Ctrl-C (or the end of the shell) stops them
#   scripts/sweep.py SPEC --out DIR --scheduler tcp://127.0.0.1:8786    # in another shell
# Each worker is one single-threaded process (`dask worker --nthreads 1`), as on a real cluster,
# and finds aerom through PYTHONPATH=<build>/python (AEROM_PYTHON_DIR overrides it); on a worker
# machine of a real cluster, install aerom there (`cmake --install build`) or set the same
# PYTHONPATH, and start `dask worker tcp://SCHEDULER:8786 --nthreads 1` with Debian's /usr/bin/dask.
# AEROM_DASK_PORT sets the scheduler's port (default 8786; 0 picks a free one).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
n="${1:-2}"
if ! [[ "$n" =~ ^[0-9]+$ ]] || [ "$n" -lt 1 ] || [ "$n" -gt 256 ]; then
  echo "dask-local-cluster.sh: N: expected a worker count in 1..256, got '$n'" >&2; exit 2
fi
port="${AEROM_DASK_PORT:-8786}"
python_dir="${AEROM_PYTHON_DIR:-$root/build/python}"
[ -f "$python_dir/aerom/__init__.py" ] || { echo "dask-local-cluster.sh: no aerom package in $python_dir (scripts/build.sh aerom_python)" >&2; exit 2; }
work="$(mktemp -d)"
pids=()
stop() {
  trap - EXIT INT TERM
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap stop EXIT INT TERM
/usr/bin/dask scheduler --host 127.0.0.1 --port "$port" --no-dashboard --scheduler-file "$work/scheduler.json" \
  >"$work/scheduler.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -s "$work/scheduler.json" ] && break; sleep 0.1; done
[ -s "$work/scheduler.json" ] || { echo "dask-local-cluster.sh: the scheduler did not start:" >&2; cat "$work/scheduler.log" >&2; exit 1; }
address="$(/usr/bin/python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["address"])' "$work/scheduler.json")"
for k in $(seq "$n"); do
  PYTHONPATH="$python_dir${PYTHONPATH:+:$PYTHONPATH}" /usr/bin/dask worker "$address" --nthreads 1 --no-dashboard \
    --name "worker-$k" --local-directory "$work/worker-$k" >"$work/worker-$k.log" 2>&1 &
  pids+=($!)
done
echo "scheduler $address with $n worker(s); Ctrl-C stops them"
echo "  /usr/bin/python3 $root/scripts/sweep.py SPEC --out DIR --scheduler $address"
wait "${pids[0]}"
