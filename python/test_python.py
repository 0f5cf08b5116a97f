#!/usr/bin/python3
"""Tests of the Python bindings (run by ctest with PYTHONPATH set to the module's folder)."""
import math
import os
import sys

import numpy as np

import aerom

ROBOT = os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", "robots", "zhao2022_aerom.urdf")
sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # checks.py, after the build's aerom
from checks import check, tally  # noqa: E402


robot = aerom.Robot(ROBOT)
check(robot.nq == 6, "6 joints")
check(abs(robot.total_mass - 90.6) < 1e-12, "total mass 90.6 kg")
check(len(robot.warnings) == 3, "three triangle-inequality warnings")
check(repr(robot) == f"<aerom.Robot '{robot.name}': 6 joints, 90.6 kg>", f"Robot's repr names it: {robot!r}")
try:
    aerom.Robot(ROBOT, strict=True)
    check(False, "strict mode refuses the paper's inertias")
except ValueError as e:
    check("triangle inequality" in str(e), "strict error names the reason")

# The drawing and the chain, as the 3D views use them.
shapes = robot.visuals
check(len(shapes) == 22 and not any(s["stand_in"] for s in shapes), "22 <visual> shapes in the example robot")
check({s["kind"] for s in shapes} == {"box", "cylinder", "sphere"}, "boxes, cylinders and spheres")
bodies, ee = robot.forward_kinematics(np.zeros(6))
check(len(bodies) == 7 and np.allclose(bodies[0], np.eye(4)), "forward_kinematics: base identity and 6 links")
check(np.allclose(ee[:3, 3], [0.88, 0, -1.22], atol=1e-15), "forward_kinematics: tool tip at (0.88, 0, -1.22) m at q = 0")
qr = np.random.default_rng(4).uniform(-1, 1, 6)
T = np.eye(4)
for j, qi in zip(robot.joints, qr):
    k = np.asarray(j["axis"])
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(4)
    R[:3, :3] = np.eye(3) + np.sin(qi) * K + (1 - np.cos(qi)) * K @ K
    T = T @ j["parent_to_joint"] @ R
check(np.allclose(T @ robot.end_effector_placement, robot.forward_kinematics(qr)[1], atol=1e-14),
      "joints and end_effector_placement rebuild forward_kinematics")
check(robot.end_effector_body == 6, "the tool is on the last link")
# A camera mid-arm (tests/data/odd6.urdf, on link 3): its body's placement times its offset.
camera = aerom.Robot(os.path.join(os.environ["AEROM_SOURCE_DIR"], "tests", "data", "odd6.urdf"), end_effector="camera")
cam_bodies, cam_ee = camera.forward_kinematics(qr)
check(camera.end_effector_body == 3 and np.allclose(cam_bodies[3] @ camera.end_effector_placement, cam_ee, atol=1e-15),
      "a mid-arm end effector: end_effector_body and its placement rebuild forward_kinematics")
try:
    robot.forward_kinematics(np.zeros(5))
    check(False, "forward_kinematics refuses a wrong size")
except ValueError as e:
    check("q: expected 6" in str(e), "forward_kinematics names q")
check(aerom.Robot(ROBOT, end_effector="link6").end_effector_frame == "link6", "Robot(end_effector=...) chooses the frame")

# Pickling: a Robot by its URDF text and edits, a Case by its YAML text, overrides and robot.
import pickle  # noqa: E402
edited_robot = robot.with_payload(1.5).with_body(2, mass=1.3, com=[0.2, 0.0, 0.01])
again = pickle.loads(pickle.dumps(edited_robot))
check(all(np.array_equal(again.body(i)["inertia"], edited_robot.body(i)["inertia"]) and
          again.body(i)["mass"] == edited_robot.body(i)["mass"] for i in range(7)), "a pickled robot keeps its edits")
base_case = aerom.load_case(os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", "case2.yaml"), seed=7)
check(repr(base_case).startswith("<aerom.Case 'case2' (") and "6 joints, 6 decision variables" in repr(base_case),
      f"Case's repr names it: {base_case!r}")
for c in (base_case, base_case.with_robot(edited_robot)):
    c2 = pickle.loads(pickle.dumps(c))
    x = c.straight_line()
    check(c2.cost(x).to_json() == c.cost(x).to_json() and c2.source == c.source and c2.inputs == c.inputs,
          f"a pickled case plans the same problem ({c.source})")

# Locked joints: a quadrotor with spinning rotors and a gripper (tests/data/quad_rotors_gripper.urdf).
QUAD = os.path.join(os.environ["AEROM_SOURCE_DIR"], "tests", "data", "quad_rotors_gripper.urdf")
OFF_ARM = [f"rotor_{k}_joint" for k in range(4)] + ["finger_left_joint", "finger_right_joint"]
quad = aerom.Robot(QUAD, lock_joints=OFF_ARM)
check(quad.nq == 2 and quad.lock_joints == OFF_ARM, f"locked rotors and fingers leave the 2-joint arm ({quad!r})")
quad_again = pickle.loads(pickle.dumps(quad.with_payload(0.1)))
check(quad_again.nq == 2 and quad_again.lock_joints == OFF_ARM and
      abs(quad_again.total_mass - quad.total_mass - 0.1) < 1e-15, "a pickled robot keeps its locked joints")
try:
    aerom.Robot(QUAD)
    check(False, "a robot whose rotors branch off the base is refused")
except ValueError as e:
    check("branching tree" in str(e) and "lock" in str(e), f"the branching error says what to do: {e}")
try:
    aerom.Robot(QUAD, lock_joints=OFF_ARM + ["rotor_9_joint"])
    check(False, "an unknown locked joint is refused")
except ValueError as e:
    check("locked joint 'rotor_9_joint'" in str(e), f"the error names the joint: {e}")
quad_case = aerom.parse_case(f"""robot: {QUAD}
lock_joints: {OFF_ARM}
mode: free
q0_deg: [0, 30]
qf_deg: [40, -20]
T_s: 3
limits: {{q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 90}}
trajectory: {{formulation: general, degree: 8}}
""", "quad.yaml")
quad_case2 = pickle.loads(pickle.dumps(quad_case))
x = quad_case.straight_line()
check(quad_case2.cost(x).to_json() == quad_case.cost(x).to_json() and quad_case2.inputs["lock_joints"] == OFF_ARM,
      "a case with locked joints pickles")
check(quad_case.with_robot(quad.with_payload(0.2)).cost(x).gamma1 != quad_case.cost(x).gamma1,
      "with_robot takes a robot with locked joints")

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
t, pose, stats = aerom.simulate(robot, P, 20.0, integrator="magnus6", steps=12)
t2, pose2, stats2 = aerom.simulate(robot, P, 20.0, integrator="cvode-adams", rtol=1e-12, atol=1e-14, samples=[0.0, 20.0])
check(len(t) == 13 and stats["twist_evaluations"] == 36, "magnus6: 12 steps, 36 twist evaluations")
check(np.max(np.abs(pose[-1] - pose2[-1])) < 1e-9, "magnus6 vs cvode final pose")
check(stats2["com_drift_m"] < 1e-9, "CVODE keeps the CoM fixed")
try:
    aerom.simulate(robot, P, 20.0, integrator="cvode-adams", rtol=1e-15, atol=1e-300)
    check(False, "CVODE failure raises")
except RuntimeError as e:
    check("CV_ERR_FAILURE" in str(e), "CVODE's flag in the error")

# Sizes are checked: a short q is a ValueError, never a read out of bounds.
for call in (lambda: robot.momentum_matrices(q[:5]), lambda: robot.generalized_jacobian(q[:3]),
             lambda: robot.base_twist(q, qd[:2]), lambda: aerom.simulate(robot, P[:5], 20.0)):
    try:
        call()
        check(False, "a wrong-sized argument raises")
    except ValueError as e:
        check("expected" in str(e), "the size error says what was expected: " + str(e))

# Finite arguments whose result overflows (qdot of 1e308 times the momentum map), and edits that
# make the robot too large for doubles, raise ValueError: never NaN or inf handed back.
for call, fragment in ((lambda: robot.base_twist(q, np.full(6, 1e308)), "base_twist: the result is not finite"),
                       (lambda: robot.base_twist_derivative(q, np.full(6, 1e308)), "not finite"),
                       (lambda: robot.with_body(6, mass=1e308), "too large for doubles"),
                       (lambda: robot.with_payload(1e308), "too large for doubles"),
                       (lambda: robot.with_body(7, mass=1.0), "index must be 0 (base) .. 6"),
                       (lambda: robot.with_body(2, inertia=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]), "symmetric")):
    try:
        call()
        check(False, "refused: " + fragment)
    except ValueError as e:
        check(fragment in str(e), f"the error says '{fragment}': {e}")

# Arguments out of range are ValueErrors naming the argument, before any work (a T of 1e-300 s
# returned a non-finite pose; steps=10**7 ran for minutes; atol=inf was accepted).
for call, fragment in ((lambda: aerom.simulate(robot, P, 1e-300, integrator="magnus4"), "T: must be in"),
                       (lambda: aerom.simulate(robot, P, 20.0, steps=10**7), "simulate: steps: must be"),
                       (lambda: aerom.simulate(robot, P, 20.0, steps=0), "simulate: steps: must be"),
                       (lambda: aerom.simulate(robot, P, 20.0, integrator="cvode-adams", rtol=float("nan")),
                        "simulate: rtol: must be"),
                       (lambda: aerom.simulate(robot, P, 20.0, integrator="cvode-adams", samples=[0.0, 5.0, 2.0]),
                        "simulate: samples[2]: sample times must increase strictly"),
                       (lambda: aerom.simulate(robot, P, 20.0, integrator="cvode-adams", samples=[0.0, 25.0]),
                        "simulate: samples[1]: must be within [0, T]"),
                       (lambda: aerom.sensitivity(robot, P, 20.0, atol=float("inf")), "sensitivity: atol: must be"),
                       (lambda: aerom.sensitivity(robot, P, 20.0, rtol=0.0), "sensitivity: rtol: must be")):
    try:
        call()
        check(False, "refused: " + fragment)
    except ValueError as e:
        check(fragment in str(e), f"the error says '{fragment}': {e}")

# The closed-form configuration derivative of the twist agrees with central differences of
# base_twist (step 1e-6 rad: truncation ~1e-12, rounding ~1e-10 relative).
D = robot.base_twist_derivative(q, qd)
for j in range(6):
    e = np.zeros(6)
    e[j] = 1e-6
    wp, vp = robot.base_twist(q + e, qd)
    wm, vm = robot.base_twist(q - e, qd)
    fd = np.concatenate([vp - vm, wp - wm]) / 2e-6
    check(np.max(np.abs(fd - D[:, j])) < 1e-8 * max(1.0, np.max(np.abs(D))), f"d twist / dq_{j}")

# An initial base pose: case 3's (-5, 5, -5) deg start is the first sample, and the motion is the
# same rotation composed on the right (the ODE is left-invariant: R(t) = R0 R_identity(t)).
def rot(qw, qx, qy, qz):
    return np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
                     [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
                     [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)]])
t3, pose3, _ = aerom.simulate(robot, P, 20.0, integrator="magnus6", steps=12, base_rpy_deg=[-5, 5, -5],
                              base_position_m=[1, 2, 3])
R0 = rot(*pose3[0, :4])
check(np.allclose(pose3[0, 4:], [1, 2, 3], atol=0), "initial position")
check(np.allclose(R0 @ rot(*pose[-1, :4]), rot(*pose3[-1, :4]), atol=1e-13), "R(T) = R0 R_identity(T)")

# The planning layer from Python: a case, its cost, a plan, a parameter study in-process.
case_text = f"""robot: {ROBOT}
name: py-small
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
limits: {{qdot_max_deg_s: 10, qddot_max_deg_s2: 5}}
search: {{particles: 6, iterations: 15, threads: 1}}
integrator: {{steps: 20, quadrature_panels: 5}}
refine: {{candidates: 1, steps: 30, quadrature_panels: 6}}
"""
case = aerom.parse_case(case_text, "py-small.yaml")
check(case.name == "py-small" and case.decision_size == 6, "parse_case")
terms = case.cost(case.straight_line())
check(terms.gamma1 > 0 and terms.gamma2 > 0 and len(terms.dq_deg) == 6, "Case.cost terms")
check(terms.to_json()["gamma1"] == terms.gamma1 and terms.to_json()["dq_deg"] == terms.dq_deg, "Case.cost as JSON")
report = case.plan()
summary = report.summary
check(summary.limits.respected and summary.case_name == "py-small", "Case.plan summary")
# Case.cost measures as the report does (the reference integration by default), and says so.
planned = case.decision(report.control_points)
check(case.cost(planned).total == summary.cost.total and case.cost(planned).integrator.method == "cvode-adams" and
      case.cost(planned, integration="refine").integrator.method == "magnus6" and
      case.cost(planned, integration="search").integrator.quadrature_panels is not None,
      "Case.cost: the reference integration by default, the refine's and the search's on request")
try:
    case.cost(planned, integration="cvode")
    check(False, "Case.cost refuses an unknown integration")
except ValueError as e:
    check("reference, refine, search" in str(e), "Case.cost names the integrations: " + str(e))
check(report.control_points.shape == (6, 6) and report.pose.shape == (401, 7) and report.t.shape == (401,),
      "Case.plan trajectory")
check(len(report.convergence) == summary.search.iterations + 1, "search log: iteration 0 and one per iteration")
# The typed summary is summary.json's content, field for field (to_json is generated from it).
sj = summary.to_json()
check(sj["cost"]["total"] == summary.cost.total and sj["search"]["evaluations"] == summary.search.evaluations and
      sj["limits"]["joints"][0]["margin_qdot_deg_s"] == summary.limits.joints[0].margin_qdot_deg_s and
      sj["refine"]["best"]["start"] == summary.refine.best.label and sj["inputs"] == summary.inputs and
      sj["base_final"] == summary.base_final and sj["wall_time_s"]["total"] == summary.wall_time_s.total and
      sj["base_disturbance"]["angle_turned_deg"] == summary.base_disturbance.angle_turned_deg > 0,
      "PlanSummary.to_json() is its fields")
check(summary.brief().startswith("py-small: Gamma = "), "PlanSummary.brief: " + summary.brief())
acc = summary.refine.accuracy
check(acc.windows == sj["refine"]["accuracy_check"]["windows"] and acc.windows >= 4 and
      acc.clearance_reference == float("inf") and "clearance_reference_m" not in sj["refine"]["accuracy_check"],
      "AccuracyCheck: windows, and no clearance without constraints.collision")
best = summary.refine.best
check(best.steps == acc.steps and best.panels == acc.panels and
      [c.steps for c in summary.refine.candidates] == [c["steps"] for c in sj["refine"]["candidates"]],
      "RefinedCandidate.steps/panels: the winner's are the accuracy check's, as in summary.json")
# A case with an edited robot names the edit in its errors (the case file alone was blamed).
heavy = case.with_robot(robot.with_body(6, mass=robot.body(6)["mass"] * 2))
check(heavy.source == "py-small.yaml (robot from Case.with_robot)", "with_robot names the edit: " + heavy.source)

# One record per NLP evaluation; a Gauss-Newton projection (the paper formulation's refine) records
# its iterates only, not its backtracking trials (refine.hpp, RefinedCandidate::history).
projected_only = best.status == "PROJECTED"
check(not best.refined or
      (1 <= len(report.refine_convergence) <= best.evaluations if projected_only
       else len(report.refine_convergence) == best.evaluations),
      "refine log: one record per evaluation (per iterate for a projection) of the winner")
check(all(r["phase"] in ("solve", "closest approach", "projection") for r in report.refine_convergence),
      "refine log phases")
# Payload on the last link: a heavier hand turns the base more for the same joint path.
finals = []
for mass in (1.0, 7.0):
    c = case.with_robot(robot.with_body(6, mass=mass))
    _, pz, _ = aerom.simulate(c.robot, P, 20.0)
    finals.append(np.linalg.norm(pz[-1, 1:4]))
check(finals[1] > finals[0], "a heavier last link turns the base more")
check(robot.body(6)["mass"] == 4.0, "with_body leaves the original robot unchanged")
try:
    aerom.parse_case(case_text.replace("T_s: 20", "T_s: -1"), "bad.yaml")
    check(False, "a bad case raises")
except aerom.InputError as e:
    check("bad.yaml: T_s: must be > 0" in str(e), "InputError names source and field: " + str(e))
# CVODES sensitivity of the final attitude to the last link's mass against central differences of
# simulate on Robot.with_body (CVODE at rtol 1e-12; step 1e-3 kg: truncation ~1e-9 relative).
s = aerom.sensitivity(robot, P, 20.0, wrt="inertia", rtol=1e-12, atol=1e-14)
check(s["jacobian"].shape == (7, 28), "7 outputs x (mass + 3 moments) of 7 bodies")
col = s["parameters"].index("link6.mass")
def final_rotvec(rb):
    _, pz, _ = aerom.simulate(rb, P, 20.0, integrator="cvode-adams", rtol=1e-12, atol=1e-14, samples=[0.0, 20.0])
    w, v = pz[-1, 0], pz[-1, 1:4]
    return 2 * math.atan2(np.linalg.norm(v), w) * v / np.linalg.norm(v)
m6 = robot.body(6)["mass"]
fd = (final_rotvec(robot.with_body(6, mass=m6 + 1e-3)) - final_rotvec(robot.with_body(6, mass=m6 - 1e-3))) / 2e-3
check(np.max(np.abs(fd - s["jacobian"][3:6, col])) < 1e-6 * np.max(np.abs(fd)), f"d log R(T) / d m6: {fd} vs {s['jacobian'][3:6, col]}")

# Case.decision inverts Case.control_points (here the general formulation, and a free end).
for name in ("case2-general", "case4-ee-general"):
    c = aerom.load_case(os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", name + ".yaml"))
    x = c.straight_line() + np.random.default_rng(5).uniform(-0.1, 0.1, c.decision_size)
    check(np.allclose(c.decision(c.control_points(x)), x, atol=1e-13, rtol=0), f"{name}: decision(control_points(x)) = x")

# with_body's arguments of the wrong shape: a ValueError naming the argument (was pybind11's cast error).
for kw, fragment in ((dict(com="abc"), "with_body: com: expected 3 numbers"), (dict(inertia=[1, 1, 1]), "with_body: inertia: expected a 3x3")):
    try:
        robot.with_body(6, **kw)
        check(False, f"with_body accepted {kw}")
    except ValueError as e:
        check(fragment in str(e), f"{kw}: {e}")

# One set of defaults and names with the CLI, and a trajectory file simulated as written.
import json as _json  # noqa: E402
import subprocess as _subprocess  # noqa: E402
import tempfile as _tempfile  # noqa: E402
check(aerom.simulate.__doc__.count("integrator: str = 'cvode-adams'") == 1, "simulate defaults to cvode-adams, as the CLI")
check("rtol: float = 1e-12" in aerom.sensitivity.__doc__ and "wrt: str = 'control-points'" in aerom.sensitivity.__doc__,
      "sensitivity defaults as the CLI (rtol 1e-12, wrt control-points)")
try:
    aerom.sensitivity(robot, P, 20.0, wrt="control_points")
    check(False, "wrt='control_points' refused (one spelling: control-points)")
except ValueError as e:
    check("control-points, inertia" in str(e), f"the wrt error names the spellings ({e})")
aerom_exe = os.environ.get("AEROM_EXECUTABLE")
# The program runs without the interpreter's ASan preload (the sanitized job's): it has its own runtime.
exe_env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONMALLOC")}
if aerom_exe:
    version = _subprocess.run([aerom_exe, "--version"], capture_output=True, text=True, env=exe_env).stdout.strip()
    check(version == "aerom " + aerom.__version__, f"aerom --version = aerom.__version__ ({version})")
    with _tempfile.TemporaryDirectory() as tmp:
        for name in ("case1", "case3"):
            out = os.path.join(tmp, name)
            r = _subprocess.run([aerom_exe, "plan", os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", name + ".yaml"),
                                 "--out", out, "--quiet"], capture_output=True, text=True, env=exe_env)
            check(r.returncode == 0, f"{name}: plan ({r.stderr.strip()})")
            traj = aerom.read_trajectory(os.path.join(out, "trajectory.json"), robot.nq)
            summary = _json.load(open(os.path.join(out, "summary.json")))
            check(traj["mode"] == summary["inputs"]["mode"], f"{name}: trajectory.json records the mode ({traj['mode']})")
            # The file's initial pose and mode are used: the final pose is the report's.
            _, pose_t, _ = aerom.simulate(robot, trajectory=traj, rtol=1e-12, atol=1e-14)
            if summary["inputs"]["mode"] == "free":
                want = summary["base_final"]["quaternion_wxyz"] + summary["base_final"]["position_m"]
                check(np.abs(pose_t[-1] - want).max() < 1e-9, f"{name}: simulate(trajectory=) ends at the report's pose")
            else:
                check(np.array_equal(pose_t[-1], pose_t[0]), f"{name}: a fixed-base trajectory keeps the base still")
            try:
                aerom.simulate(robot, traj["control_points"], traj["T"], trajectory=traj)
                check(False, "simulate refuses trajectory with control_points")
            except ValueError as e:
                check("give it alone" in str(e), str(e))
            # sensitivity takes the file's pose and mode too, as `aerom sensitivity` does.
            sens = aerom.sensitivity(robot, trajectory=traj)
            explicit = aerom.sensitivity(robot, traj["control_points"], traj["T"], fixed=traj["mode"] == "fixed",
                                         base_position_m=traj["base_initial"]["position_m"],
                                         base_rpy_deg=traj["base_initial"]["rpy_deg"])
            check(np.array_equal(sens["jacobian"], explicit["jacobian"]) and np.array_equal(sens["values"], explicit["values"]),
                  f"{name}: sensitivity(trajectory=) is the explicit call "
                  f"({np.abs(sens['jacobian'] - explicit['jacobian']).max():.3g}, {np.abs(sens['values'] - explicit['values']).max():.3g}; "
                  f"{traj['base_initial']}, {traj['mode']})")
            if traj["mode"] == "fixed":
                check(not sens["jacobian"].any(), f"{name}: a held base's sensitivities are all zero")
            else:
                check(np.abs(sens["jacobian"]).max() > 1e-3, f"{name}: the free base's sensitivities are not zero")
            # PlanReport.write writes the folder aerom plan writes, file for file (the timings aside).
            pyout = os.path.join(tmp, name + "-python")
            aerom.load_case(os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", name + ".yaml")).plan().write(pyout)
            check(sorted(os.listdir(pyout)) == sorted(os.listdir(out)), f"{name}: write() writes the CLI's files")
            for f in ("trajectory.csv", "trajectory.json", "convergence.csv", "refine_convergence.csv"):
                check(open(os.path.join(pyout, f), "rb").read() == open(os.path.join(out, f), "rb").read(),
                      f"{name}: write()'s {f} is the CLI's, byte for byte")

            def untimed(d):
                d = dict(d)
                d.pop("wall_time_s")
                d["refine"] = dict(d["refine"])
                d["refine"]["candidates"] = [{k: v for k, v in c.items() if k != "seconds"} for c in d["refine"]["candidates"]]
                d["refine"]["best"] = {k: v for k, v in d["refine"]["best"].items() if k != "seconds"}
                return d
            check(untimed(_json.load(open(os.path.join(pyout, "summary.json")))) == untimed(summary),
                  f"{name}: write()'s summary.json is the CLI's but for the timings")
            # The torques of the written trajectory: trajectory.csv's tau columns (the same
            # computation, %.17g in the file), and summary.json's exact peaks, bit for bit.
            csv = np.genfromtxt(os.path.join(out, "trajectory.csv"), delimiter=",", names=True)
            jt = aerom.joint_torques(robot, trajectory=traj, samples=list(csv["t"]))
            tau_csv = np.column_stack([csv[f"tau{i + 1}"] for i in range(robot.nq)])
            scale = np.abs(tau_csv).max()
            check(np.abs(jt["tau"] - tau_csv).max() <= 1e-15 * scale,
                  f"{name}: joint_torques = trajectory.csv's tau ({np.abs(jt['tau'] - tau_csv).max():.2g})")
            check(jt["exact_peak_abs_Nm"] == summary["joint_torques"]["exact_peak_abs_Nm"],
                  f"{name}: joint_torques' exact peaks are summary.json's")
            check(all(p >= np.abs(tau_csv[:, i]).max() for i, p in enumerate(jt["exact_peak_abs_Nm"])),
                  f"{name}: the exact peaks are not below any sample")

# Gravity on a fixed base (docs/dynamics.md): the plan's trajectory.json carries it, and
# joint_torques takes it from there or as gravity_m_s2 with the base's attitude; the weight is felt.
gravity_case = aerom.parse_case(f"""robot: {ROBOT}
mode: fixed
gravity_m_s2: [0.5, 0, -9.80665]
base: {{initial: {{rpy_deg: [10, -20, 30]}}}}
q0_deg: [0, 30, 30, 20, 50, 30]
qf_deg: [10, 0, 60, 10, 30, 20]
T_s: 20
limits: {{qdot_max_deg_s: 10, qddot_max_deg_s2: 5}}
cost: {{gamma1: 0}}
search: {{particles: 10, iterations: 20}}
""", "py-gravity.yaml")
with _tempfile.TemporaryDirectory() as tmp:
    gout = os.path.join(tmp, "gravity")
    gravity_report = gravity_case.plan()
    gravity_report.write(gout)
    gtraj = aerom.read_trajectory(os.path.join(gout, "trajectory.json"), robot.nq)
    check(list(gtraj["gravity_m_s2"]) == [0.5, 0, -9.80665], f"trajectory.json carries the gravity ({gtraj['gravity_m_s2']})")
    gcsv = np.genfromtxt(os.path.join(gout, "trajectory.csv"), delimiter=",", names=True)
    gtau = np.column_stack([gcsv[f"tau{i + 1}"] for i in range(robot.nq)])
    from_file = aerom.joint_torques(robot, trajectory=gtraj, samples=list(gcsv["t"]))
    given = aerom.joint_torques(robot, gtraj["control_points"], gtraj["T"], samples=list(gcsv["t"]), fixed=True,
                                base_rpy_deg=[10, -20, 30], gravity_m_s2=[0.5, 0, -9.80665])
    weightless = aerom.joint_torques(robot, gtraj["control_points"], gtraj["T"], samples=list(gcsv["t"]), fixed=True)
    check(np.abs(from_file["tau"] - gtau).max() <= 1e-15 * np.abs(gtau).max(), "joint_torques(trajectory=) in gravity = trajectory.csv")
    check(np.array_equal(from_file["tau"], given["tau"]), "joint_torques: gravity_m_s2 and base_rpy_deg = the trajectory's")
    check(np.abs(gtau - weightless["tau"]).max() > 1.0, "the arm's weight is in the torques (N m)")
    check("gravity [0.5, 0, -9.80665]" in _json.load(open(os.path.join(gout, "summary.json")))["joint_torques"]["model"],
          "summary.json names the torques' gravity")
for call in (lambda: aerom.joint_torques(robot, gtraj["control_points"], gtraj["T"], gravity_m_s2=[0, 0, -9.81]),
             lambda: aerom.joint_torques(robot, trajectory=gtraj, gravity_m_s2=[0, 0, -9.81]),
             lambda: aerom.parse_case(case_text.replace("mode: free", "mode: free\ngravity_m_s2: [0, 0, -9.81]"), "g.yaml")):
    try:
        call()
        check(False, "gravity refused with a free base, or given twice")
    except ValueError as e:
        check("gravity" in str(e), f"gravity refused: {e}")

# A folder that is not an aerom output is refused, and left as it was.
case1_report = aerom.load_case(os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", "case1.yaml")).plan()
with _tempfile.TemporaryDirectory() as tmp:
    keep = os.path.join(tmp, "notes.txt")
    open(keep, "w").write("mine\n")
    try:
        case1_report.write(tmp)
        check(False, "write() refuses a folder that is not an aerom output")
    except ValueError as e:
        check("is not an aerom output folder" in str(e) and os.listdir(tmp) == ["notes.txt"], f"write() refused: {e}")

# Collision geometry and distances (docs/collision.md).
solids = robot.collisions
check(len(solids) == len(shapes) and all(a["kind"] == b["kind"] and np.array_equal(a["placement"], b["placement"])
                                         for a, b in zip(solids, shapes)),
      "the example robot's <collision> shapes repeat its visuals")
dist = robot.distances(np.zeros(6))
check(len(dist["pairs"]) == len(dist["distance"]) == dist["point_a"].shape[0] and dist["point_b"].shape[1] == 3,
      "Robot.distances: one distance and two nearest points per pair")
check(not any(n.startswith("base_link") and "link1:" in n for n in dist["pairs"]), "no pair of adjacent bodies")
gaps = dist["distance"] > 0
check(np.allclose(np.linalg.norm(dist["point_b"] - dist["point_a"], axis=1)[gaps], dist["distance"][gaps], atol=1e-9),
      "the nearest points are the distance apart")
c5 = aerom.load_case(os.path.join(os.environ["AEROM_SOURCE_DIR"], "examples", "case5-collision.yaml"))
check(len(c5.collision_pairs) > 100 and any("obstacle 'post'" in n for n in c5.collision_pairs),
      "Case.collision_pairs: the robot's pairs and the post")
along = c5.distances(c5.straight_line(), samples=list(np.linspace(0, c5.T, 401)))
worst = np.unravel_index(np.argmin(along["distance"]), along["distance"].shape)
check(along["distance"].shape == (401, len(c5.collision_pairs)) and along["margin_m"] == 0.02, "Case.distances shape")
check(along["distance"][worst] < 0 and along["pairs"][worst[1]] == "tool0:box#2 / obstacle 'post'",
      "the straight line carries the gripper into the post (%.4f m)" % along["distance"][worst])
try:
    case.distances(case.straight_line())
    check(False, "distances without constraints.collision is refused")
except ValueError as e:
    check("constraints.collision" in str(e), "the refusal names constraints.collision")

# leastLimitScales: hex3's joint 1 turns 40 deg in 4.6 s within 10 deg/s and 20 deg/s^2, which a
# rest-to-rest motion can (4.5 s at least) and no degree-8 curve can; the case says so too.
fast = aerom.load_case(os.path.join(os.environ["AEROM_SOURCE_DIR"], "tests", "data", "hex3-too-fast.yaml"))
scales = fast.least_limit_scales(tight=True)
check([s["joint"] for s in scales] == [0, 1, 2], "least_limit_scales: one entry per limited joint")
check(scales[0]["unattainable"] and not scales[1]["unattainable"], "joint 1 alone is out of reach at degree 8")
check(1 < scales[0]["lower"] <= scales[0]["upper"] <= scales[0]["lower"] * (1 + 1e-5), "its bounds bracket the factor")
check(len(fast.case_warnings) == 1 and "no curve of trajectory.degree 8" in fast.case_warnings[0],
      "case_warnings: the case says it")
check(base_case.case_warnings == [] and base_case.least_limit_scales() == [], "the paper formulation: nothing to certify")
# Its plan is over the limits by the least factor, found by the refine's least-excess solve
# (docs/refine.md): at the LP's lower bound, to the 1e-6 relative (kCertifiedExcessRtol) within
# which the objective is minimized again.
fast_summary = fast.plan().summary
fast_best = fast_summary.refine.best
check(fast_summary.infeasibility() == "its verdict is 'limits not respected'" and
      case1_report.summary.infeasibility() == "",
      "PlanSummary.infeasibility: " + fast_summary.infeasibility())
e = fast_best.limit_excess_factor
check(fast_best.least_possible_excess and fast_best.excess_beyond_certified <= 1e-6 * (1 + e) and
      scales[0]["lower"] * (1 - 1e-12) <= 1 + e <= scales[0]["lower"] * (1 + 1e-6),
      "RefinedCandidate.limit_excess_factor: %.10f over, the LP's bracket [%.10f, %.10f]; least_possible_excess %s" %
      (e, scales[0]["lower"] - 1, scales[0]["upper"] - 1, fast_best.least_possible_excess))
cert = fast_summary.refine.certificate
check(cert.unattainable and cert.velocity_acceleration_excess == [scales[0]["lower"] - 1, 0.0, 0.0] and
      case1_report.summary.refine.certificate.unattainable is False,
      "RefineReport.certificate: %s %s" % (cert.unattainable, cert.velocity_acceleration_excess))

# refine.variables (docs/refine.md, "Smooth variables"): the paper formulation refuses smooth, and
# a general case plans in them and says so.
try:
    aerom.parse_case(case_text.replace("refine: {candidates: 1,", "refine: {variables: smooth, candidates: 1,"), "s.yaml")
    check(False, "refine.variables: smooth is refused with the paper formulation")
except ValueError as e:
    check("refine.variables: smooth needs the general formulation" in str(e), "the refusal names the field: " + str(e))
smooth_case = aerom.parse_case(case_text.replace(
    "refine: {candidates: 1,", "trajectory: {formulation: general, degree: 7}\n"
    "refine: {variables: smooth, candidates: 0, late_starts: 0, random_starts: 0, accuracy_check: false,"), "s.yaml")
smooth_summary = smooth_case.plan().summary
check(smooth_summary.refine.solver.endswith("smooth variables (unit acceleration energy)") and
      smooth_summary.refine.best.refined and smooth_summary.limits.respected and
      smooth_summary.to_json()["inputs"]["refine"]["variables"] == "smooth",
      "a plan in smooth variables: " + smooth_summary.refine.solver)

sys.exit(tally())
