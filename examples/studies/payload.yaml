# Study 2 (part): case 2 in the paper formulation against a point payload at the end effector
# (Robot.with_payload: merged into the last link), 0 to 5 kg in 100 steps.
#   /usr/bin/python3 scripts/sweep.py examples/studies/payload.yaml --out out/studies/payload
# With q^f given, the paper formulation's plan is the quintic whatever the search finds (dq = 0
# fixes x = P_{i,5} = q^f; refine projects onto it exactly), so the search is cut to 10 iterations:
# the x column equals the full case's plan (scripts/study_sensitivity.py checks it).
case: ../case2.yaml
set:
  search.iterations: 10
axes:
  payload_kg: {linspace: [0, 5, 100]}
