# The check behind "case3-slow: not reachable within the limits" (docs/refine.md, README): 16
# search seeds, each refining 10 starts (the search's 3 best, the straight line, 2 late and 4
# random starts drawn with the row's seed): 160 SLSQP starts that meet the exact limits as
# constraints. Every row reports its closest approach (attitude_error_to_desired_deg).
#   /usr/bin/python3 scripts/sweep.py examples/studies/case3-slow-starts.yaml --out out/studies/case3-slow-starts
case: ../case3-slow.yaml
set:
  refine.candidates: 3
  refine.late_starts: 2
  refine.random_starts: 4
axes:
  seed: {range: [1, 17]}
