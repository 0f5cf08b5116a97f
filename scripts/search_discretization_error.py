#!/usr/bin/python3
"""How far the search's discretization ranks candidates from the accurate cost (docs/case-files.md).

For each motion, 30 random decisions uniform within +-30 deg of the straight line's (the search
box), and the straight line itself, evaluates Gamma = Gamma_1 + Gamma_2 with Case.cost at
Magnus6 with (steps, quadrature panels) = (12, 5), (8, 4), (6, 3) and against (96, 40), and
prints the largest relative error over the random points beside the spread of Gamma over them
(standard deviation over mean): a discretization ranks the candidates when its error is far
below the spread. The motions: the paper formulation's examples case2, case3 and case4-ee; case2
on the example robot with a 3 kg base (inertia diag(0.05, 0.05, 0.09) kg m^2); the same with the
joints swinging 90-150 deg in T = 4 s; and case3 with those swings.

Usage: scripts/search_discretization_error.py
"""
import os
import sys
import tempfile

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.environ.get("AEROM_PYTHON_DIR", os.path.join(ROOT, "build", "python")))
import aerom  # noqa: E402

SETTINGS = [(12, 5), (8, 4), (6, 3)]
REFERENCE = (96, 40)
SWING_Q0 = [-60, -40, 60, -80, 50, -90]
SWING_QF = [60, 50, -70, 80, -60, 90]


def load(example, steps, panels, directory, robot=None, **changes):
    """The example with `changes` to its fields and the refine's discretization set (Case.cost
    evaluates there); `robot` (an aerom.Robot) replaces its robot (Case.with_robot)."""
    with open(os.path.join(ROOT, "examples", example + ".yaml")) as f:
        d = yaml.safe_load(f)
    d["robot"] = os.path.join(ROOT, "examples", d["robot"])
    d.update(changes)
    d.setdefault("refine", {}).update({"steps": steps, "quadrature_panels": panels})
    path = os.path.join(directory, "case.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(d, f)
    case = aerom.load_case(path)
    return case.with_robot(robot) if robot is not None else case


def gamma(case, x):
    c = case.cost(x, integration="refine").to_json()  # the case's own steps and panels
    return c["gamma1"] + c["gamma2"]


def main():
    rng = np.random.default_rng(1)
    # The example robot with a 3 kg base: where the base turns most.
    light = aerom.Robot(os.path.join(ROOT, "examples", "robots", "zhao2022_aerom.urdf")).with_body(
        0, mass=3.0, inertia=[[0.05, 0, 0], [0, 0.05, 0], [0, 0, 0.09]])
    with tempfile.TemporaryDirectory() as tmp:
        motions = [
            ("case2", "case2", {}),
            ("case3", "case3", {}),
            ("case4-ee", "case4-ee", {}),
            ("case2 with a 3 kg base", "case2", {"robot": light}),
            ("the same, joints swinging 90-150 deg in T = 4 s", "case2",
             {"robot": light, "q0_deg": SWING_Q0, "qf_deg": SWING_QF, "T_s": 4}),
            ("case3's robot, the same swings", "case3", {"q0_deg": SWING_Q0, "qf_deg": SWING_QF}),
        ]
        print("| motion | " + " | ".join(f"{s} steps, {p} panels" for s, p in SETTINGS) + " | spread of Gamma |")
        print("|---|" + "---|" * (len(SETTINGS) + 1))
        for name, example, changes in motions:
            reference = load(example, *REFERENCE, tmp, **dict(changes))
            x0 = np.asarray(reference.straight_line())
            xs = [x0 + np.deg2rad(rng.uniform(-30, 30, x0.size)) for _ in range(30)]
            exact = np.array([gamma(reference, x) for x in xs])
            errors = []
            for steps, panels in SETTINGS:
                case = load(example, steps, panels, tmp, **dict(changes))
                values = np.array([gamma(case, x) for x in xs])
                errors.append(np.max(np.abs(values - exact) / np.abs(exact)))
            spread = exact.std() / exact.mean()
            print(f"| {name} | " + " | ".join(f"{e:.1e}" for e in errors) + f" | {100 * spread:.0f} % |")


if __name__ == "__main__":
    main()
