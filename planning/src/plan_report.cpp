// The typed plan report's JSON and brief (aerom/planning/plan_report.hpp).
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "aerom/planning.hpp"

namespace aerom {
namespace {

nlohmann::json json3(const Vec3<double>& v) { return {v.x(), v.y(), v.z()}; }

// null for an absent value.
template <typename T>
nlohmann::json orNull(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json orNull(const std::vector<std::optional<double>>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& x : v) out.push_back(orNull(x));
  return out;
}

// A matrix as a list of its rows.
std::vector<std::vector<double>> rowsOf(const Eigen::MatrixXd& P) {
  std::vector<std::vector<double>> rows(P.rows(), std::vector<double>(P.cols()));
  for (int i = 0; i < P.rows(); ++i)
    for (int j = 0; j < P.cols(); ++j) rows[i][j] = P(i, j);
  return rows;
}

// Every number in the report must be finite: a NaN or inf is an error, never written.
void checkFinite(const nlohmann::json& j, const std::string& where) {
  if (j.is_number_float() && !std::isfinite(j.get<double>()))
    throw std::runtime_error("plan report: " + where + " is not finite");
  if (j.is_object())
    for (const auto& [k, v] : j.items()) checkFinite(v, where.empty() ? k : where + "." + k);
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i) checkFinite(j[i], where + "[" + std::to_string(i) + "]");
}

nlohmann::json limitsJson(const LimitsReport& l) {
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& j : l.joints) joints.push_back(j.toJson());
  return {{"respected", l.respected}, {"joints", joints}};
}

nlohmann::json searchJson(const SearchReport& s) {
  return {{"algorithm", s.algorithm},          {"iterations", s.iterations},
          {"stop_reason", s.stop_reason},      {"evaluations", s.evaluations},
          {"best_objective", s.best_objective}, {"best_violation", s.best_violation},
          {"warnings", s.warnings}};
}

nlohmann::json refineJson(const RefineReport& r) {
  nlohmann::json all = nlohmann::json::array();
  for (const auto& rc : r.candidates) all.push_back(refinedCandidateJson(rc));
  nlohmann::json out = {{"solver", r.solver},
                        {"objective", r.objective},
                        {"equality_constraints", r.equality_constraints},
                        {"verdict", r.verdict},
                        {"winner", r.winner},
                        {"improved_on_search", r.improved_on_search},
                        {"best", refinedCandidateJson(r.best)},
                        {"candidates", all},
                        {"limits_certificate",
                         {{"unattainable", r.certificate.unattainable},
                          {"velocity_acceleration_excess", r.certificate.velocity_acceleration_excess},
                          {"torque_excess", r.certificate.torque_excess}}}};
  const AccuracyCheck& a = r.accuracy;
  if (a.checked)
    out["accuracy_check"] = {{"passed", a.passed}, {"rounds", a.rounds}, {"steps", a.steps},
                             {"quadrature_panels", a.panels}, {"objective_discrete", a.objective_discrete},
                             {"objective_reference", a.objective_reference},
                             {"constraint_norm_reference", a.constraint_norm_reference},
                             {"windows", a.windows},
                             {"reference", "cvode-adams rtol 1e-12"}};
  if (a.checked && std::isfinite(a.clearance_reference)) out["accuracy_check"]["clearance_reference_m"] = a.clearance_reference;
  return out;
}

nlohmann::json reportIntegrationJson(const ReportIntegration& r) {
  return {{"integrator", r.integrator}, {"rtol", r.rtol}, {"atol", r.atol},
          {"system_com_drift_m", orNull(r.system_com_drift_m)}, {"quaternion_norm_drift", r.quaternion_norm_drift}};
}

nlohmann::json jointTorquesJson(const JointTorqueReport& t) {
  nlohmann::json out = {{"model", t.model},
                        {"peak_abs_Nm", t.peak_abs_Nm},
                        {"peak_time_s", t.peak_time_s},
                        {"exact_peak_abs_Nm", t.exact_peak_abs_Nm},
                        {"exact_peak_time_s", t.exact_peak_time_s},
                        {"energy_balance_max_relative", t.energy_balance_max_relative}};
  if (t.respected) {
    out["limit_Nm"] = orNull(t.limit_Nm);
    out["margin_Nm"] = orNull(t.margin_Nm);
    out["respected"] = *t.respected;
  }
  return out;
}

nlohmann::json clearanceJson(const ClearanceReport& c) {
  return {{"distance_m", c.distance_m}, {"pair", orNull(c.pair)}, {"time_s", c.time_s}};
}

nlohmann::json collisionJson(const CollisionReport& c) {
  return {{"margin_m", c.margin_m},
          {"pairs", c.pairs},
          {"check", {{"step_s", c.check_step_s}, {"base_pose", "cvode-adams, rtol 1e-12"}}},
          {"minimum", clearanceJson(c.minimum)},
          {"straight_line", clearanceJson(c.straight_line)},
          {"respected", c.respected}};
}

}  // namespace

nlohmann::json EndEffectorFinal::toJson() const {
  return {{"position_m", json3(position_m)}, {"rpy_deg", json3(rpy_deg)},
          {"position_error_m", position_error_m}, {"attitude_error_deg", orNull(attitude_error_deg)}};
}

namespace {

nlohmann::json endEffectorJson(const EndEffectorReport& e) {
  nlohmann::json out = e.target;  // the target as read, then where the plan ends
  out["final"] = e.final.toJson();
  out["ee_error_refine_discretization"] = {{"position_m", e.ee_error_position_m},
                                           {"attitude_deg", orNull(e.ee_error_attitude_deg)}};
  if (e.naive) {
    const NaiveBaselineReport& n = *e.naive;
    out["naive"] = {{"what", "fixed-base inverse kinematics of the target as q^f, then the same planner"},
                    {"q_final_deg", n.q_final_deg},
                    {"final", n.final.toJson()},
                    {"base_disturbance", n.base_disturbance.toJson()},
                    {"cost", {{"gamma1", n.gamma1}, {"total", n.total}}},
                    {"limits_respected", n.limits_respected},
                    {"wall_time_s", n.wall_time_s}};
  }
  return out;
}

}  // namespace

nlohmann::json IntegrationUsed::toJson() const {
  nlohmann::json out = {{"method", method}};
  if (rtol) out["rtol"] = *rtol;
  if (atol) out["atol"] = *atol;
  if (steps) out["steps"] = *steps;
  if (quadrature_panels) out["quadrature_panels"] = *quadrature_panels;
  return out;
}

CostReport costReport(const CostTerms<double>& t, const PlanningProblem& p, std::optional<IntegrationUsed> integrator) {
  CostReport c;
  c.gamma1 = t.gamma1;
  c.gamma2 = t.gamma2;
  c.total = t.objective();
  c.norm = normName(p.norm);
  c.dq_deg.resize(t.dq.size());
  for (int i = 0; i < t.dq.size(); ++i) c.dq_deg[i] = t.dq[i] * kDegPerRad;
  c.base_error_position_m = t.base_error.head<3>();
  c.base_error_attitude_deg = t.base_error.tail<3>() * kDegPerRad;
  c.limit_violation_hull = {{t.limit_violation[0], t.limit_violation[1], t.limit_violation[2]}};
  c.integrator = std::move(integrator);
  return c;
}

double CostReport::dqMaxDeg() const {
  double m = 0;
  for (double d : dq_deg) m = std::max(m, std::abs(d));
  return m;
}

nlohmann::json CostReport::toJson() const {
  nlohmann::json out = {
      {"gamma1", gamma1},
      {"gamma2", gamma2},
      {"total", total},
      {"norm", norm},
      {"dq_deg", dq_deg},
      {"base_error", {{"position_m", json3(base_error_position_m)}, {"attitude_deg", json3(base_error_attitude_deg)}}},
      {"limit_violation_hull", {{"q_rad", limit_violation_hull[0]}, {"qdot_rad_s", limit_violation_hull[1]},
                                {"qddot_rad_s2", limit_violation_hull[2]}}}};
  if (integrator) out["integrator"] = integrator->toJson();
  return out;
}

nlohmann::json BaseDisturbance::toJson() const {
  return {{"peak_attitude_deg", peak_attitude_deg}, {"peak_position_m", peak_position_m},
          {"final_attitude_deg", final_attitude_deg}, {"final_position_m", final_position_m},
          {"angle_turned_deg", angle_turned_deg}};
}

nlohmann::json BaseToDesired::toJson() const {
  return {{"attitude_error_deg", attitude_error_deg},
          {"position_error_m", position_error_m},
          {"integrator", "cvode-adams rtol 1e-12 (the reported trajectory)"}};
}

nlohmann::json JointLimitReport::toJson() const {
  return {{"joint", joint},
          {"q_range_deg", q_range_deg},
          {"peak_qdot_deg_s", peak_qdot_deg_s},
          {"peak_qddot_deg_s2", peak_qddot_deg_s2},
          {"peak_qdot_over_limit", peak_qdot_over_limit},
          {"peak_qddot_over_limit", peak_qddot_over_limit},
          {"margin_q_deg", orNull(margin_q_deg)},
          {"margin_qdot_deg_s", margin_qdot_deg_s},
          {"margin_qddot_deg_s2", margin_qddot_deg_s2},
          {"respected", respected}};
}

nlohmann::json refinedCandidateJson(const RefinedCandidate& rc) {
  return nlohmann::json{{"start", rc.label}, {"refined", rc.refined}, {"status", rc.status},
                        {"feasible", rc.feasible}, {"objective", rc.objective}, {"gamma", rc.gamma},
                        {"steps", rc.steps}, {"quadrature_panels", rc.panels},
                        {"constraint_norm", rc.constraint_norm}, {"limit_violation_exact", rc.limit_violation},
                        {"geometric_excess", rc.geometric_excess}, {"limit_excess_factor", rc.limit_excess_factor},
                        {"excess_beyond_certified", rc.excess_beyond_certified},
                        {"least_possible_excess", rc.least_possible_excess},
                        {"violation", rc.violation}, {"evaluations", rc.evaluations}, {"solves", rc.solves},
                        {"limit_rows", rc.limit_rows}, {"closest_approach", rc.closest_approach},
                        {"seconds", rc.seconds}};
}

nlohmann::json PlanSummary::toJson() const {
  nlohmann::json out = {
      {"case", case_name},
      {"inputs", inputs},
      {"T_s", T_s},
      {"degree", degree},
      {"formulation", formulation},
      {"control_points_rad", rowsOf(control_points_rad)},
      {"q_final_deg", q_final_deg},
      {"dq_deg", dq_deg},
      {"qdot_final_deg_s", qdot_final_deg_s},
      {"qddot_final_deg_s2", qddot_final_deg_s2},
      {"base_final", poseJson(base_final)},
      {"base_disturbance", base_disturbance.toJson()},
      {"base_final_to_desired", base_final_to_desired ? base_final_to_desired->toJson() : nlohmann::json(nullptr)},
      {"cost", cost.toJson()},
      {"cost_refine_discretization", cost_refine_discretization.toJson()},
      {"cost_search_discretization", cost_search_discretization.toJson()},
      {"limits", limitsJson(limits)},
      {"search", searchJson(search)},
      {"refine", refine ? refineJson(*refine) : nlohmann::json(nullptr)},
      {"report_integration", reportIntegrationJson(report_integration)},
      {"joint_torques", jointTorquesJson(joint_torques)},
      {"robot_warnings", robot_warnings},
      {"case_warnings", case_warnings},
      {"robot_file", robot_file},
      {"end_effector_frame", end_effector_frame},
      {"wall_time_s", {{"search", wall_time_s.search}, {"refine", wall_time_s.refine}, {"total", wall_time_s.total}}}};
  if (collision) out["collision"] = collisionJson(*collision);
  if (end_effector) out["end_effector"] = endEffectorJson(*end_effector);
  checkFinite(out, "");
  return out;
}

namespace {
// A plan over its limits or its margin that no certificate explains: no start found a motion that
// keeps `what`, which is not to say that none exists.
std::string noStartKept(const char* what) {
  return std::string("; no start kept ") + what +
         ", and no check of the case says that no motion can: more starts (refine.random_starts) may find one that does";
}
}  // namespace

std::string PlanSummary::brief() const {
  char head[160];
  std::snprintf(head, sizeof head, ": Gamma = %.6g, search %d iterations (", cost.total, search.iterations);
  char dq[64];
  std::snprintf(dq, sizeof dq, "), dq max %.3g deg, final base rpy ", cost.dqMaxDeg());
  const Vec3<double> rpy = rpyDegrees(base_final);
  std::string out = case_name + head + search.stop_reason + dq + json3(rpy).dump() + " deg, limits " +
                    (limits.respected ? "respected" : "VIOLATED");
  if (refine) out += ", " + refine->verdict + " (winner: " + refine->winner + ")";
  if (refine && refine->best.limit_excess_factor > 0) {
    // How far over: the factor the actuator limits would have to be raised by (docs/refine.md),
    // and whether that is the least any motion needs, no motion keeps them, or neither is known:
    // then it is the starts that did not find a motion within them (docs/refine.md, "Multi-start").
    const char* why = refine->best.least_possible_excess ? ", and no motion is less over (certified)"
                      : refine->certificate.unattainable ? ", and no motion keeps them (certified: the case's warnings)"
                                                         : nullptr;
    char over[96];
    std::snprintf(over, sizeof over, ", its velocity, acceleration or torque peaks up to %.4g times their limits",
                  1 + refine->best.limit_excess_factor);
    out += over + (why ? std::string(why) : noStartKept("them"));
  }
  if (collision) {
    // Below the margin is never certified: a case whose start or (held) end breaks it is refused.
    char clearance[96];
    std::snprintf(clearance, sizeof clearance, ", clearance %.4g m", collision->minimum.distance_m);
    out += clearance;
    if (collision->minimum.distance_m < collision->margin_m)
      out += std::string(" (below the collision margin") + (refine ? noStartKept("it") : "") + ")";
  }
  if (end_effector) {
    // "0.59 m / 1.2 deg", or "0.59 m" for a target given as a position.
    const auto miss = [](const EndEffectorFinal& f) {
      char text[96];
      if (f.attitude_error_deg)
        std::snprintf(text, sizeof text, "%.3g m / %.3g deg", f.position_error_m, *f.attitude_error_deg);
      else
        std::snprintf(text, sizeof text, "%.3g m", f.position_error_m);
      return std::string(text);
    };
    out += ", end effector " + miss(end_effector->final) + " from the target";
    if (end_effector->naive) out += " (naive baseline: " + miss(end_effector->naive->final) + ")";
  }
  char tail[32];
  std::snprintf(tail, sizeof tail, ", %.3f s", wall_time_s.total);
  return out + tail;
}

std::string PlanSummary::infeasibility() const {
  if (refine && refine->verdict != "reached" && refine->verdict != "within the limits")
    return "its verdict is '" + refine->verdict + "'";
  if (!refine && !limits.respected) return "its limits are not respected";
  if (collision && collision->minimum.distance_m < collision->margin_m)
    return "its clearance is below the collision margin";
  return "";
}

}  // namespace aerom
