#!/usr/bin/env bash
# The main job: set-up, build, plan the paper's three case studies, their general-formulation
# variants, the end-effector targets of case 4, the collision constraint of case 5 and the torque
# limits of case 6, draw their figures,
# and print the reproduction table. Also runs the base-pose integrator study. Outputs in out/ (override with AEROM_OUT).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh" aerom aerom_python   # only what this job runs (no tests, no benchmarks)
aerom="${AEROM_BUILD_DIR:-$root/build}/apps/aerom"
out="${AEROM_OUT:-$root/out}"
mkdir -p "$out"

echo "== robot =="
"$aerom" robot "$root/examples/robots/zhao2022_aerom.urdf"

echo "== case studies =="
cases="case1 case2 case3 case2-general case3-general case2-zero case3-slow case4-ee case4-ee-general case5-collision case6-torque"
for c in $cases; do
  "$aerom" plan "$root/examples/$c.yaml" --out "$out/$c" --quiet
  /usr/bin/python3 "$root/scripts/plot_case.py" "$out/$c" >/dev/null
done

echo "== 3D views: snapshots, motion.mp4, view.html (two at a time) =="
views_start=$(date +%s%N)
printf "$out/%s\n" $cases | xargs -P 2 -n 5 /usr/bin/python3 "$root/scripts/view_case.py"
echo "views of the eleven cases: $(( ($(date +%s%N) - views_start) / 1000000 )) ms"

echo "== Gamma_1 against the Bezier degree (case2-general) =="
/usr/bin/python3 "$root/scripts/degree_trend.py" "$root/examples/case2-general.yaml" --degrees 8 10 12 14 16 \
  | tee "$out/degree_trend.md"

echo "== base-pose integrator study (paper robot, case 2 motion) =="
/usr/bin/python3 "$root/scripts/integrator_work_precision.py" --aerom "$aerom" --out "$out/integrator_work_precision" | tail -n 2

echo "== reproduction table (paper vs aerom) =="
/usr/bin/python3 "$root/scripts/reproduction_table.py" "$out"
