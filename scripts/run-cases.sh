#!/usr/bin/env bash
# The main job: set-up, build, then run what aerom can do today on the paper's robot.
# Writes into out/ (override with AEROM_OUT).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
aerom="${AEROM_BUILD_DIR:-$root/build}/apps/aerom"
out="${AEROM_OUT:-$root/out}"
robot="$root/examples/robots/zhao2022_aerom.urdf"
mkdir -p "$out"

echo "== robot =="
"$aerom" robot "$robot"

echo "== base-pose integration along the paper's case 2 motion (quintic, T = 20 s) =="
for integ in cvode-adams cvode-bdf rk4 lie; do
  "$aerom" simulate --robot "$robot" --trajectory "$root/examples/trajectories/case2_quintic.json" \
    --integrator "$integ" --out "$out/simulate-case2-$integ"
done

echo "== work-precision study =="
/usr/bin/python3 "$root/scripts/integrator_study.py" --aerom "$aerom" --out "$out/integrator_study"

if [ -x "${AEROM_BUILD_DIR:-$root/build}/apps/aerom" ] && "$aerom" plan --help >/dev/null 2>&1; then
  : # the planner runs here once it exists (issue 6)
else
  echo "== case studies =="
  echo "not there yet: the planner (aerom plan, cases 1-3) is issue 6; costs (issue 4) and HPSO (issue 5) come first."
fi
