#!/usr/bin/python3
"""Tests of the Python bindings (run by ctest with PYTHONPATH set to the module's folder)."""
import math
import os
import sys

import numpy as np

import aerom

ROBOT = os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", "robots", "zhao2022_aerom.urdf")
failures = []
checks = 0


def check(cond, what):
    global checks
    checks += 1
    if not cond:
        failures.append(what)
        print("FAILED:", what)


robot = aerom.Robot(ROBOT)
check(robot.nq == 6, "6 joints")
check(abs(robot.total_mass - 90.6) < 1e-12, "total mass 90.6 kg")
check(len(robot.warnings) == 3, "three triangle-inequality warnings")
try:
    aerom.Robot(ROBOT, strict=True)
    check(False, "strict mode refuses the paper's inertias")
except ValueError as e:
    check("triangle inequality" in str(e), "strict error names the reason")

rng = np.random.default_rng(1)
q, qd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
w, v = robot.base_twist(q, qd)
Hb, Hbm = robot.momentum_matrices(q)
xi = -np.linalg.solve(Hb, Hbm @ qd)
# Same map two ways (O(n) elimination vs the 6x6 solve): agreement to rounding.
check(np.allclose(xi[:3], v, atol=1e-14) and np.allclose(xi[3:], w, atol=1e-14), "twist = -Hb^-1 Hbm qdot")
check(Hb.shape == (6, 6) and Hbm.shape == (6, 6), "matrix shapes")
check(robot.generalized_jacobian(q).shape == (6, 6), "J_g shape")

# Case 2 quintic: Magnus6 at 12 steps and CVODE agree on the final pose to ~1e-10.
q0 = np.radians([5, -10, 10, 20, -10, -20])
qf = np.radians([-10, -20, 0, 0, 0, -40])
P = np.column_stack([q0, q0, q0, qf, qf, qf])
t, pose, stats = aerom.simulate(robot, P, 20.0)
t2, pose2, stats2 = aerom.simulate(robot, P, 20.0, integrator="cvode-adams", rtol=1e-12, atol=1e-14, samples=[0.0, 20.0])
check(len(t) == 13 and stats["twist_evaluations"] == 36, "magnus6: 12 steps, 36 twist evaluations")
check(np.max(np.abs(pose[-1] - pose2[-1])) < 1e-9, "magnus6 vs cvode final pose")
check(stats2["com_drift_m"] < 1e-9, "CVODE keeps the CoM fixed")
try:
    aerom.simulate(robot, P, 20.0, integrator="cvode-adams", rtol=1e-30, atol=1e-30)
    check(False, "CVODE failure raises")
except RuntimeError as e:
    check("CV_TOO_MUCH_ACC" in str(e), "CVODE's flag in the error")

print(f"{checks - len(failures)} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
