#!/usr/bin/env bash
# scripts/plot_case.py on a fixed-base and a free-base plan: every figure as PNG and SVG, no base
# figures for the fixed base, and a missing input named.
set -euo pipefail
aerom="$1"
src="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAILED: $*" >&2; exit 1; }
"$aerom" plan "$src/examples/case1.yaml" --out "$work/case1" --quiet >/dev/null
"$aerom" plan "$src/examples/case2.yaml" --out "$work/case2" --quiet >/dev/null
for c in case1 case2; do /usr/bin/python3 "$src/scripts/plot_case.py" "$work/$c" >/dev/null; done
for f in convergence joint_angles joint_velocities joint_accelerations; do
  for c in case1 case2; do
    for ext in png svg; do [ -s "$work/$c/$f.$ext" ] || fail "$c: $f.$ext missing"; done
  done
done
for f in base_attitude base_position; do
  for ext in png svg; do
    [ -s "$work/case2/$f.$ext" ] || fail "case2: $f.$ext missing"
    [ ! -e "$work/case1/$f.$ext" ] || fail "case1 (fixed base): $f.$ext drawn"
  done
done
grep -q "paper Fig. 12a" "$work/case2/base_attitude.svg" || fail "case2: attitude figure does not name paper Fig. 12a"
/usr/bin/python3 -c "
from PIL import Image
import sys
w, h = Image.open(sys.argv[1]).size
sys.exit(0 if w >= 1000 else 1)" "$work/case2/joint_angles.png" || fail "joint_angles.png below 150 dpi size"
rm "$work/case2/convergence.csv"
if /usr/bin/python3 "$src/scripts/plot_case.py" "$work/case2" 2>"$work/err"; then fail "missing convergence.csv accepted"; fi
grep -q "missing convergence.csv" "$work/err" || fail "the error does not name the missing file"
echo "plot_case: all checks passed"
