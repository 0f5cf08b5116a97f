# Study 2: case 2 in the general formulation (case2-general), re-planned in every row (search and
# refine), one parameter at a time: each body's mass and principal moments (inertia_scale scales
# all three) by +-20 %, and a mass added at link 6's CoM (body.6.mass 4 -> 9 kg, 5 values).
# scripts/study_sensitivity.py runs it.
case: ../case2-general.yaml
sampling: each
axes:
  body.6.mass: {linspace: [4, 9, 5]}
  body.0.mass_scale: [0.8, 1.2]
  body.0.inertia_scale: [0.8, 1.2]
  body.1.mass_scale: [0.8, 1.2]
  body.1.inertia_scale: [0.8, 1.2]
  body.2.mass_scale: [0.8, 1.2]
  body.2.inertia_scale: [0.8, 1.2]
  body.3.mass_scale: [0.8, 1.2]
  body.3.inertia_scale: [0.8, 1.2]
  body.4.mass_scale: [0.8, 1.2]
  body.4.inertia_scale: [0.8, 1.2]
  body.5.mass_scale: [0.8, 1.2]
  body.5.inertia_scale: [0.8, 1.2]
  body.6.mass_scale: [0.8, 1.2]
  body.6.inertia_scale: [0.8, 1.2]
