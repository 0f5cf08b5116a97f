// aerom/planning.hpp: the planning layer: case files, the plan report, trajectory files.
//
// Above refine/ (robot -> kinematics -> Bezier -> base pose -> cost -> search -> refine ->
// planning), below the CLI and the Python module, which are thin skins over these calls:
//  - loadPlanningCase / parsePlanningCase: the case schema (docs/case-files.md), every field
//    validated, errors naming the source, the field and the reason (InputError). Defaults come
//    from the option structs themselves (RefineOptions, HpsoOptions, IntegratorSettings, ...),
//    so each default lives in one place.
//  - planCase / analyzePlan: search then refine, and the plan report (costs, peak and final base
//    disturbance, exact limit margins, drift, timings) as typed fields (PlanSummary,
//    aerom/planning/plan_report.hpp) whose toJson() is summary.json, with the reported trajectory
//    integrated by CVODE Adams at rtol 1e-12.
//  - readTrajectoryFile / trajectoryFileJson: TRAJ.json (docs/file-formats.md), which `plan`
//    writes as trajectory.json and `simulate`, `cost` and `sensitivity` read.
//
// Units: radians, metres, seconds inside; degrees only in the files, where the field name says
// so (`_deg`, `_deg_s`, `_deg_s2`). Frames: the base pose is inertial (world); see
// kinematics/robot_model.hpp for the base frame B.
//
// Ownership: a PlanningCase is a value; its problems share the constant robot model
// (std::shared_ptr<const RobotModel>); copies are independent and can be planned on any thread.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/planning/plan_report.hpp"
#include "aerom/refine.hpp"

namespace aerom {

/// A user-facing failure: a bad input file, field or value. what() names the file (or source),
/// the field and the reason.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads a whole file; InputError naming the path when it cannot (also for a folder).
std::string readTextFile(const std::string& path);

/// The maneuver times T (s) that case files and TRAJ.json accept: below a millisecond or beyond
/// about eleven days a maneuver is a typo, and the integrators' step control breaks down there.
constexpr double kMinManeuverTime = 1e-3, kMaxManeuverTime = 1e6;

/// 17 significant digits: round-trips every double.
std::string formatDouble(double v);

/// Values that replace a case's own (the CLI's --robot, --threads, --seed, --algorithm).
struct CaseOverrides {
  std::string robot_path;                 // a URDF instead of the case's `robot` (empty: the case's)
  std::optional<int> threads;             // search.threads and refine.threads
  std::optional<std::uint64_t> seed;      // search.seed (and the refine's random starts)
  std::optional<std::string> algorithm;   // search.algorithm
  std::string robot_urdf;                 // the robot's URDF text instead of reading the file (a
                                          // pickled case on another machine); errors name robot_path
};

/// An end-effector pose target in the inertial frame (paper Eq. 16, 19): the case's
/// `end_effector` section. With `constrain` position or pose the final configuration q(T) is a
/// decision (BezierFormulation free end) and refine meets the target exactly (equalities on the
/// end-effector pose at T, the base pose at T from the integration); `none` only reports the miss.
struct EndEffectorTarget {
  enum class Constrain { None, Position, Pose };
  std::string frame;                  // the robot's end-effector frame (a link or fixed frame)
  Placement<double> target;           // inertial: R (attitude), t (position, m)
  // The case gave the target's attitude (target.rpy_deg). Without it the target is a position:
  // R is the identity only as a placeholder, no attitude miss is reported or weighed, and the
  // naive baseline's inverse kinematics is on the position alone.
  bool has_attitude = true;
  Constrain constrain = Constrain::Pose;
  // Plan the naive baseline too (planCase; summary.end_effector.naive): a second plan of the case
  // to naive_qf, which a parameter study may not need (case file: end_effector.naive_baseline).
  bool naive_baseline = true;
  // The naive baseline's end: fixed-base inverse kinematics of the target (the base held at its
  // initial pose), and its residual (m, plus rad for a pose) - the free end's initial guess too
  // unless the case gives qf_deg.
  Eigen::VectorXd naive_qf;
  double naive_ik_residual = 0;
};
std::string constrainName(EndEffectorTarget::Constrain c);  // "none" | "position" | "pose"

/// Fixed-base inverse kinematics: q within [q_min, q_max] that puts the end effector of `model`
/// at `target` (inertial) with the base held at `base`: Ceres least squares on the position (m)
/// and, with `with_attitude`, the attitude log(R_t^T R_e) (rad), from `q_start` and 8 seeded
/// perturbations of it (sigma 0.5 rad); the smallest residual wins. Each joint of it is then turned
/// by the multiple of 2 pi that brings it nearest q_start within its limits (the same pose: a
/// joint of a range wider than 2 pi, a continuous one, could otherwise end turns away from
/// where the motion starts). `residual` (optional) gets its norm.
Eigen::VectorXd fixedBaseInverseKinematics(const RobotModel& model, const BasePose<double>& base,
                                           const Placement<double>& target, bool with_attitude,
                                           const JointLimits& limits, const Eigen::VectorXd& q_start,
                                           double* residual = nullptr);

/// The end effector at the end of a plan (EndEffectorFinal, plan_report.hpp) from q(T) and the base
/// pose at T.
EndEffectorFinal endEffectorFinal(const RobotModel& model, const EndEffectorTarget& ee, const Eigen::VectorXd& q_final,
                                  const BasePose<double>& base_final);

/// A parsed, validated case file.
struct PlanningCase {
  std::string source;       // the file path, or the source name given to parsePlanningCase
  std::string name;         // `name` (default: the file's stem)
  std::string robot_path;   // the URDF, resolved against the case file's folder
  std::vector<std::string> lock_joints;  // `lock_joints`: URDF joints held fixed (RobotLoadOptions::locked_joints)
  std::shared_ptr<const RobotModel> robot;
  std::vector<std::string> robot_warnings;
  // Findings about the case itself, each naming the file and field: a T_s shorter than any motion
  // within the limits needs (minimumRestToRestTime).
  std::vector<std::string> case_warnings;
  PlanningProblem search_problem;  // the search's discretization
  PlanningProblem refine_problem;  // the refine's (finer), also used for the reports
  PlanOptions options;
  nlohmann::json echo;      // every input as used (defaults filled in), for the report
  std::optional<EndEffectorTarget> end_effector;
};

/// Which integration `caseCost` measures a decision vector with:
///  - Reference: CVODE Adams at rtol 1e-12, atol 1e-14 (referenceIntegratorSettings), the
///    quadrature error-controlled: the plan report's `cost` (the default of `aerom cost` and
///    `Case.cost`);
///  - Refine: the case's refine discretization (`refine.steps`, `quadrature_panels`; not the finer
///    one the accuracy check may have continued a plan at: that plan's `cost_refine_discretization`);
///  - Search: the search's (`integrator`, the search's quadrature).
enum class CostIntegration { Reference, Refine, Search };
CostIntegration costIntegrationFromName(const std::string& name);  // "reference" | "refine" | "search"
std::string costIntegrationName(CostIntegration which);

/// The case's problem with the integration `which` (the search's or the refine's, the latter on
/// the reference integrator for Reference).
PlanningProblem costProblem(const PlanningCase& c, CostIntegration which);
/// The cost terms of a decision vector of the case (Eq. 21-26), measured by `which`; the report
/// names the integration (CostReport::integrator). `aerom cost` and `Case.cost` print this.
CostReport caseCost(const PlanningCase& c, const Eigen::VectorXd& x, CostIntegration which = CostIntegration::Reference);

/// The naive baseline of an end-effector case: the same case planned to the fixed-base inverse
/// kinematics of the target as q^f (end fixed, the target only measured).
PlanningCase naiveBaselineCase(const PlanningCase& c);

/// Parses a case file. Relative robot paths are taken from the case file's folder.
PlanningCase loadPlanningCase(const std::string& path, const CaseOverrides& overrides = {});
/// Parses case YAML given as text; `source_name` names it in errors, `base_dir` resolves a
/// relative robot path.
PlanningCase parsePlanningCase(const std::string& yaml, const std::string& source_name,
                               const std::string& base_dir, const CaseOverrides& overrides = {});

/// The plan report: the typed summary (summary.json, plan_report.hpp), the reported trajectory
/// (CVODE Adams, rtol 1e-12, 401 samples), the search's per-iteration log and the winning refine
/// candidate's per-evaluation log (empty when refine is off or the unrefined search point won).
struct PlanReport {
  PlanSummary summary;
  BezierTrajectory<double> trajectory;
  BasePoseSolution solution;
  std::vector<IterationRecord> convergence;
  std::vector<RefineProgress> refine_convergence;
};

/// Everything of a finished plan, measured again on the refine's discretization, plus the
/// CVODE-integrated base pose. `wall_seconds` is reported as the total.
PlanReport analyzePlan(const PlanningCase& c, const PlanResult& r, double wall_seconds);

/// plan(search_problem, refine_problem, options), then analyzePlan; for an end-effector case
/// with a constrained target and end_effector.naive_baseline (the default) also the naive
/// baseline (naiveBaselineCase), reported in summary.end_effector.naive. An integrator failure
/// comes back as InputError naming the case file (the integrator's own message names no input).
PlanReport planCase(const PlanningCase& c);

/// The plan folder, as `aerom plan --out DIR` and `PlanReport.write(DIR)` (Python) write it: summary.json,
/// trajectory.csv, trajectory.json, convergence.csv and refine_convergence.csv (file-formats.md),
/// as one atomic output set (aerom/planning/output_dir.hpp). `dir` is checked before anything is
/// written (OutputDir::check; call it before planning to refuse a bad folder early).
void writePlanFolder(const PlanningCase& c, const PlanReport& report, const std::string& dir);

/// trajectory.csv: t,q1..qn,qd1..qdn,qdd1..qddn,px,py,pz,qw,qx,qy,qz,roll,pitch,yaw,ee_px,ee_py,ee_pz
/// (s, rad, rad/s, rad/s^2, m, unit quaternion, deg with R = Rz(yaw) Ry(pitch) Rx(roll), m),
/// inertial frame, 17 significant digits. Every value is checked finite (std::runtime_error).
/// Then the joint torques tau1..taun (N m, cost/dynamics.hpp: free-floating inverse dynamics for
/// `mode` free, fixed-base for fixed, in the field gravity_base (m/s^2, in B; zero for free)).
std::string trajectoryCsv(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                          const BasePoseSolution& solution, BaseMode mode, const Vec3<double>& gravity_base);

/// convergence.csv: iteration,best,mean,diversity,evaluations (the search; search fitness).
std::string convergenceCsv(const std::vector<IterationRecord>& history);
/// refine_convergence.csv: evaluation,phase,objective,constraint_violation (the refine winner;
/// objective in the refine's discretization: Gamma, or the peak attitude in deg).
std::string refineConvergenceCsv(const std::vector<RefineProgress>& history);

/// {"position_m", "quaternion_wxyz", "rpy_deg", "rotation_vector_rad"} of a base pose.
nlohmann::json poseJson(const BasePose<double>& pose);
/// Roll, pitch, yaw (deg; R = Rz(yaw) Ry(pitch) Rx(roll)) of a base pose's normalized attitude.
Vec3<double> rpyDegrees(const BasePose<double>& pose);

/// A base pose from the files' form: position (m, inertial) and roll, pitch, yaw in degrees with
/// R = Rz(yaw) Ry(pitch) Rx(roll). Case files, TRAJ.json and Python all read poses through it.
BasePose<double> basePoseFromRpyDeg(const Vec3<double>& position_m, const Vec3<double>& rpy_deg);

/// TRAJ.json: a Bezier joint trajectory and the initial base pose.
///   {"T": seconds > 0, "degree": m >= 1,
///    "control_points": [[P_10 .. P_1m], ..., [P_n0 .. P_nm]]   (one row per joint, rad),
///    "base_initial": {"position_m": [x, y, z], "rpy_deg": [roll, pitch, yaw]},   (optional)
///    "mode": "free" | "fixed",                                                  (optional)
///    "gravity_m_s2": [gx, gy, gz]}   (optional, inertial; needs mode fixed: the torques' field)
struct TrajectoryFile {
  BezierTrajectory<double> trajectory;
  BasePose<double> base_initial;
  std::optional<BaseMode> mode;  // the plan's base mode; absent in files written before aerom kept it
  Vec3<double> gravity = Vec3<double>::Zero();  // m/s^2, inertial (zero: none, the paper's model)
  /// gravity in the base frame B at t = 0, where a fixed base stays.
  Vec3<double> gravityInBase() const { return aerom::gravityInBase(base_initial, gravity); }
};
/// Parses and validates; every error names the file and the field. `joints` is the robot's count.
TrajectoryFile readTrajectoryFile(const std::string& path, int joints);
TrajectoryFile parseTrajectoryJson(const std::string& text, const std::string& source_name, int joints);
/// The decision vector of `trajectory` in a case's formulation `f` over the case's `T`: refused
/// (InputError, naming `source`) unless it has f's degree, the duration T and f's pinned control
/// points (q0, and q^f with a fixed end) exactly. `aerom cost` and `refine.starts` take files so.
Eigen::VectorXd caseDecisionOf(const BezierTrajectory<double>& trajectory, const BezierFormulation& f, double T,
                               const std::string& source);
/// The TRAJ.json text of a trajectory and initial pose (what `plan` writes as trajectory.json);
/// gravity_m_s2 only where `gravity` (inertial) is not zero.
std::string trajectoryFileJson(const BezierTrajectory<double>& trajectory, const BasePose<double>& base_initial,
                               BaseMode mode, const Vec3<double>& gravity);

/// `aerom simulate`'s and `aerom.simulate`'s CVODE output samples (uniform over [0, T]) by default.
constexpr int kSimulateSamples = 201;

/// aerom's version (the CMake project's), as `aerom --version` and `aerom.__version__` give it.
const char* versionString();

}  // namespace aerom
