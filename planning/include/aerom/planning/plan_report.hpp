// aerom/planning/plan_report.hpp: the typed plan report (summary.json), as Ceres' Solver::Summary.
//
// Every figure a plan computes is a field here; summary.json is PlanSummary::toJson() of it, and
// everything that reads a plan's figures (brief(), the naive baseline of an end-effector case, the
// CLI, the Python module and the sweep) reads these fields, never the JSON back by key. Each
// struct's comment names its key in summary.json; each field is named as its JSON key, with the
// unit in the name where the file carries one (docs/file-formats.md).
//
// Units: as the file: degrees where a name ends in _deg (_deg_s, _deg_s2), metres, seconds,
// newton metres. Frames: the base pose is inertial.
//
// Filled by analyzePlan (planning.hpp); a PlanSummary is a value and owns everything it holds.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "aerom/refine.hpp"

namespace aerom {

/// `end_effector.final`: the end effector at the end of a plan, inertial, and its errors to the
/// target; no attitude error (null) for a target given as a position (no target.rpy_deg).
struct EndEffectorFinal {
  Vec3<double> position_m = Vec3<double>::Zero(), rpy_deg = Vec3<double>::Zero();
  double position_error_m = 0;
  std::optional<double> attitude_error_deg;
  /// {"position_m", "rpy_deg", "position_error_m", "attitude_error_deg"}
  nlohmann::json toJson() const;
};

/// Which integration measured a set of cost terms: {"method", "rtol", "atol"} (the reference
/// integration) or {"method", "steps", "quadrature_panels"} (a fixed-step discretization).
struct IntegrationUsed {
  std::string method;
  std::optional<double> rtol, atol;
  std::optional<int> steps, quadrature_panels;
  nlohmann::json toJson() const;
};

/// The cost terms of a decision vector (Eq. 21-26): `cost`, `cost_refine_discretization`,
/// `cost_search_discretization`, and what `aerom cost` and `Case.cost` give.
struct CostReport {
  double gamma1 = 0, gamma2 = 0, total = 0;  // total: the objective (weights applied)
  std::string norm;                          // normName of the problem's norm
  std::vector<double> dq_deg;                // the final joint error q(T) - q^f per joint
  Vec3<double> base_error_position_m = Vec3<double>::Zero();   // base_error.position_m
  Vec3<double> base_error_attitude_deg = Vec3<double>::Zero(); // base_error.attitude_deg
  // limit_violation_hull: {q_rad, qdot_rad_s, qddot_rad_s2}, the control-point hull's excess
  std::array<double, 3> limit_violation_hull{{0, 0, 0}};
  std::optional<IntegrationUsed> integrator;  // absent for the search's discretization
  double dqMaxDeg() const;                    // max_i |dq_deg[i]|
  nlohmann::json toJson() const;
};
CostReport costReport(const CostTerms<double>& terms, const PlanningProblem& problem,
                      std::optional<IntegrationUsed> integrator = std::nullopt);

/// `base_disturbance`: the base's peak and final deviation from its initial pose over the
/// reported samples (attitude: the angle of R0^T R, at most 180 deg), and the angle it turned
/// through on the way (baseAngleTurned, cost.hpp: every turn counted).
struct BaseDisturbance {
  double peak_attitude_deg = 0, peak_position_m = 0, final_attitude_deg = 0, final_position_m = 0;
  double angle_turned_deg = 0;
  nlohmann::json toJson() const;
};

/// `base_final_to_desired`: the final base pose against the case's desired one (a re-orientation).
struct BaseToDesired {
  double attitude_error_deg = 0, position_error_m = 0;
  nlohmann::json toJson() const;  // also names the integration: the reported trajectory's
};

/// `limits.joints[]`: one joint's exact extrema (docs/refine.md) and margins (limit - peak;
/// negative = violated).
struct JointLimitReport {
  int joint = 0;                           // 1-based
  std::array<double, 2> q_range_deg{{0, 0}};
  double peak_qdot_deg_s = 0, peak_qddot_deg_s2 = 0;
  double peak_qdot_over_limit = 0, peak_qddot_over_limit = 0;
  std::optional<double> margin_q_deg;      // none: a continuous joint (null)
  double margin_qdot_deg_s = 0, margin_qddot_deg_s2 = 0;
  bool respected = false;
  nlohmann::json toJson() const;
};

/// `limits`: Eq. (19) at the exact extrema, and the torque limits (joint_torques) folded in.
struct LimitsReport {
  bool respected = false;
  std::vector<JointLimitReport> joints;
};

/// `search`.
struct SearchReport {
  std::string algorithm;
  int iterations = 0;
  std::string stop_reason;
  long evaluations = 0;
  double best_objective = 0, best_violation = 0;
  std::vector<std::string> warnings;
};

/// `refine` (null when the refine is off).
struct RefineReport {
  std::string solver, objective;  // objective: objectiveName
  int equality_constraints = 0;
  std::string verdict, winner;
  bool improved_on_search = false;
  RefinedCandidate best;
  std::vector<RefinedCandidate> candidates;
  AccuracyCheck accuracy;         // accuracy_check (absent unless accuracy.checked)
  LimitCertificate certificate;   // limits_certificate
};

/// `report_integration`: the reported trajectory's integration and its invariants' drift.
struct ReportIntegration {
  std::string integrator;
  double rtol = 0, atol = 0;
  std::optional<double> system_com_drift_m;  // free base only (null otherwise)
  double quaternion_norm_drift = 0;
};

/// `joint_torques` (cost/dynamics.hpp): peaks over the reported samples, the exact peaks, the
/// energy balance at its worst, and with torque limits each joint's limit and margin.
struct JointTorqueReport {
  std::string model;
  std::vector<double> peak_abs_Nm, peak_time_s, exact_peak_abs_Nm, exact_peak_time_s;
  double energy_balance_max_relative = 0;
  // With limits.torque_max_Nm: limit_Nm, margin_Nm (none: the joint has no limit) and respected.
  std::optional<bool> respected;
  std::vector<std::optional<double>> limit_Nm, margin_Nm;
};

/// `collision.minimum`, `collision.straight_line`: a smallest distance, its pair and time.
struct ClearanceReport {
  double distance_m = 0;
  std::optional<std::string> pair;  // none: no pair (null)
  double time_s = 0;
};

/// `collision` (with constraints.collision): the 1 ms check of docs/collision.md.
struct CollisionReport {
  double margin_m = 0;
  std::size_t pairs = 0;
  double check_step_s = 0;          // check.step_s (check.base_pose names the integration)
  ClearanceReport minimum, straight_line;
  bool respected = false;
};

/// `end_effector.naive`: the naive baseline (planning.hpp, naiveBaselineCase).
struct NaiveBaselineReport {
  std::vector<double> q_final_deg;
  EndEffectorFinal final;
  BaseDisturbance base_disturbance;
  double gamma1 = 0, total = 0;     // cost.gamma1, cost.total
  bool limits_respected = false;
  double wall_time_s = 0;
};

/// `end_effector`: the target as read (the case's echo), where the plan ends, and the refine
/// discretization's own error.
struct EndEffectorReport {
  nlohmann::json target;            // the case's end_effector section as used (its echo)
  EndEffectorFinal final;
  double ee_error_position_m = 0;                 // ee_error_refine_discretization.position_m
  std::optional<double> ee_error_attitude_deg;    // its attitude_deg (none for a position target)
  std::optional<NaiveBaselineReport> naive;
};

/// `wall_time_s`.
struct WallTimes {
  double search = 0, refine = 0, total = 0;
};

/// summary.json.
struct PlanSummary {
  std::string case_name;            // case
  nlohmann::json inputs;            // the case as used, defaults filled in (PlanningCase::echo)
  double T_s = 0;
  int degree = 0;
  std::string formulation;          // "paper" | "general"
  Eigen::MatrixXd control_points_rad;  // one row per joint
  std::vector<double> q_final_deg, qdot_final_deg_s, qddot_final_deg_s2;  // at t = T
  std::vector<double> dq_deg;       // q(T) - q^f, as cost_refine_discretization.dq_deg
  BasePose<double> base_final;      // poseJson
  BaseDisturbance base_disturbance;
  std::optional<BaseToDesired> base_final_to_desired;
  CostReport cost;                  // the reference integration's
  CostReport cost_refine_discretization, cost_search_discretization;
  LimitsReport limits;
  SearchReport search;
  std::optional<RefineReport> refine;
  ReportIntegration report_integration;
  JointTorqueReport joint_torques;
  std::vector<std::string> robot_warnings;
  std::vector<std::string> case_warnings;  // PlanningCase::case_warnings
  std::string robot_file, end_effector_frame;  // what a viewer needs to draw the plan
  WallTimes wall_time_s;
  std::optional<CollisionReport> collision;
  std::optional<EndEffectorReport> end_effector;

  /// summary.json's content. Every number is checked finite (std::runtime_error naming the key):
  /// a NaN or inf is an error, never written.
  nlohmann::json toJson() const;
  /// One line: Gamma, the search, dq, the final base attitude, limits, verdict, clearance, the end
  /// effector's miss, wall time.
  std::string brief() const;
  /// Why the plan is not feasible, "" where it is: feasible is the refine's verdict "reached" or
  /// "within the limits" (every equality met by the reference integration, every limit and path
  /// row at its exact extrema) with the clearance at 1 ms at or above the collision margin; without
  /// a refine, the limits respected at the exact extrema. (`aerom plan --require-feasible`.)
  std::string infeasibility() const;
};

/// A refine candidate as summary.json lists it (refine.best, refine.candidates[]).
nlohmann::json refinedCandidateJson(const RefinedCandidate& candidate);

}  // namespace aerom
