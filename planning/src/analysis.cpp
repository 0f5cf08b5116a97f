// analyzePlan, planCase, costTermsJson: the plan report (see planning.hpp).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "aerom/planning.hpp"

namespace aerom {
namespace {


std::vector<double> toStd(const Eigen::VectorXd& v, double scale = 1.0) {
  std::vector<double> out(v.size());
  for (int i = 0; i < v.size(); ++i) out[i] = v[i] * scale;
  return out;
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

}  // namespace

nlohmann::json costTermsJson(const CostTerms<double>& t, const PlanningProblem& p) {
  return {{"gamma1", t.gamma1},
          {"gamma2", t.gamma2},
          {"total", t.objective()},
          {"norm", normName(p.norm)},
          {"dq_deg", toStd(t.dq, kDegPerRad)},
          {"base_error", {{"position_m", toStd(t.base_error.head<3>())}, {"attitude_deg", toStd(t.base_error.tail<3>(), kDegPerRad)}}},
          {"limit_violation_hull", {{"q_rad", t.limit_violation[0]}, {"qdot_rad_s", t.limit_violation[1]},
                                    {"qddot_rad_s2", t.limit_violation[2]}}}};
}

namespace {

// The joint torques over the report's samples (cost/dynamics.hpp): each joint's peak |tau| and
// when, and the energy balance |tau . qdot - dK/dt| at its worst, relative to sum |tau_i qdot_i|.
// The exact peaks (torquePeaks: samples polished by Brent) and, with torque limits, each joint's
// limit and margin (limit - exact peak; null for a joint without a limit).
nlohmann::json jointTorquesJson(const RobotModel& model, const BezierTrajectory<double>& traj, BaseMode mode,
                                const std::vector<double>& samples, const std::vector<TorquePeak>& exact,
                                const JointLimits& limits) {
  const int n = model.nq();
  std::vector<double> peak(n, 0.0), when(n, 0.0);
  double balance = 0;
  VecX<double> q(n), qd(n), qdd(n);
  for (double t : samples) {
    traj.evaluate(t, &q, &qd, &qdd);
    const JointTorques jt = jointTorques(model, q, qd, qdd, mode);
    for (int i = 0; i < n; ++i)
      if (std::abs(jt.tau[i]) > peak[i]) {
        peak[i] = std::abs(jt.tau[i]);
        when[i] = t;
      }
    const double scale = (jt.tau.array() * qd.array()).abs().sum();
    if (scale > 0) balance = std::max(balance, std::abs(jt.power - jt.kinetic_energy_rate) / scale);
  }
  std::vector<double> exact_peak(n), exact_when(n);
  for (int i = 0; i < n; ++i) exact_peak[i] = exact[i].peak_abs, exact_when[i] = exact[i].time;
  nlohmann::json out = {
      {"model", mode == BaseMode::Free ? "free-floating inverse dynamics: zero momentum, no external force, no gravity"
                                       : "fixed-base inverse dynamics, no gravity"},
      {"peak_abs_Nm", peak}, {"peak_time_s", when}, {"exact_peak_abs_Nm", exact_peak}, {"exact_peak_time_s", exact_when},
      {"energy_balance_max_relative", balance}};
  if (limits.hasTorqueLimits()) {
    nlohmann::json limit = nlohmann::json::array(), margin = nlohmann::json::array();
    for (int i = 0; i < n; ++i) {
      const bool limited = std::isfinite(limits.torque_max[i]);
      limit.push_back(limited ? nlohmann::json(limits.torque_max[i]) : nlohmann::json(nullptr));
      margin.push_back(limited ? nlohmann::json(limits.torque_max[i] - exact_peak[i]) : nlohmann::json(nullptr));
    }
    out["limit_Nm"] = limit;
    out["margin_Nm"] = margin;
    out["respected"] = torqueLimitExcess(exact, limits) == 0;
  }
  return out;
}

// Eq. (19) at the exact extrema, with the margins to each limit (limit - peak, negative = violated).
nlohmann::json exactLimitsJson(const LimitMargins& margins, const JointLimits& L) {
  nlohmann::json limits = nlohmann::json::array();
  for (const auto& j : margins.joints) {
    const int i = j.joint;
    limits.push_back({{"joint", i + 1}, {"q_range_deg", {j.q.lo * kDegPerRad, j.q.hi * kDegPerRad}},
                      {"peak_qdot_deg_s", j.qdot.absMax() * kDegPerRad}, {"peak_qddot_deg_s2", j.qddot.absMax() * kDegPerRad},
                      {"peak_qdot_over_limit", j.qdot.absMax() / L.qdot_max[i]},
                      {"peak_qddot_over_limit", j.qddot.absMax() / L.qddot_max[i]},
                      // null: no position limit (a continuous joint)
                      {"margin_q_deg", std::isfinite(std::min(j.margin_q_low, j.margin_q_high))
                                           ? nlohmann::json(std::min(j.margin_q_low, j.margin_q_high) * kDegPerRad)
                                           : nlohmann::json(nullptr)},
                      {"margin_qdot_deg_s", j.margin_qdot * kDegPerRad}, {"margin_qddot_deg_s2", j.margin_qddot * kDegPerRad},
                      {"respected", j.respected()}});
  }
  return limits;
}

// The reported trajectory's samples (CVODE dense output), uniform over [0, T].
constexpr int kReportSamples = 401;

// A matrix as a list of its rows.
std::vector<std::vector<double>> rowsOf(const Eigen::MatrixXd& P) {
  std::vector<std::vector<double>> rows(P.rows(), std::vector<double>(P.cols()));
  for (int i = 0; i < P.rows(); ++i)
    for (int j = 0; j < P.cols(); ++j) rows[i][j] = P(i, j);
  return rows;
}

// The base's peak and final deviation from its initial pose over the reported samples.
nlohmann::json baseDisturbanceJson(const BasePoseSolution& sol, const BasePose<double>& initial) {
  const Mat3<double> R0 = initial.attitude.toRotationMatrix();
  const auto angle = [&](const BasePose<double>& x) {
    return logSO3<double>(Mat3<double>(R0.transpose() * x.attitude.normalized().toRotationMatrix())).norm();
  };
  double peak_att = 0, peak_pos = 0;
  for (const auto& x : sol.pose) {
    peak_att = std::max(peak_att, angle(x));
    peak_pos = std::max(peak_pos, (x.position - initial.position).norm());
  }
  const BasePose<double>& xf = sol.pose.back();
  return {{"peak_attitude_deg", peak_att * kDegPerRad}, {"peak_position_m", peak_pos},
          {"final_attitude_deg", angle(xf) * kDegPerRad}, {"final_position_m", (xf.position - initial.position).norm()}};
}

nlohmann::json baseToDesiredJson(const BasePose<double>& xf, const BasePose<double>& desired) {
  return {{"attitude_error_deg",
           logSO3<double>(Mat3<double>(desired.attitude.normalized().toRotationMatrix().transpose() *
                                       xf.attitude.normalized().toRotationMatrix())).norm() * kDegPerRad},
          {"position_error_m", (xf.position - desired.position).norm()},
          {"integrator", "cvode-adams rtol 1e-12 (the reported trajectory)"}};
}

nlohmann::json costWithIntegrator(const CostTerms<double>& terms, const PlanningProblem& p, nlohmann::json integrator) {
  nlohmann::json j = costTermsJson(terms, p);
  j["integrator"] = std::move(integrator);
  return j;
}

nlohmann::json candidateJson(const RefinedCandidate& rc) {
  return nlohmann::json{{"start", rc.label}, {"refined", rc.refined}, {"status", rc.status},
                        {"feasible", rc.feasible}, {"objective", rc.objective}, {"gamma", rc.gamma},
                        {"constraint_norm", rc.constraint_norm}, {"limit_violation_exact", rc.limit_violation},
                        {"violation", rc.violation}, {"evaluations", rc.evaluations}, {"solves", rc.solves},
                        {"limit_rows", rc.limit_rows}, {"closest_approach", rc.closest_approach},
                        {"seconds", rc.seconds}};
}

// The headline figures (the end effector's are added by the caller).
PlanFigures figuresOf(const PlanningCase& c, const PlanResult& r, const CostTerms<double>& reference_terms,
                      const BasePose<double>& xf, bool respected, double wall_seconds) {
  PlanFigures f;
  f.case_name = c.name;
  f.cost_total = reference_terms.objective();
  f.gamma1 = reference_terms.gamma1;
  for (int i = 0; i < reference_terms.dq.size(); ++i) f.dq_max_deg = std::max(f.dq_max_deg, std::abs(reference_terms.dq[i] * kDegPerRad));
  f.search_iterations = r.search.iterations;
  f.stop_reason = stopReasonName(r.search.reason);
  f.base_final_rpy_deg = rpyDegrees(xf);
  f.limits_respected = respected;
  f.refined = c.options.refine.enabled;
  if (f.refined) {
    f.refine_verdict = r.refine.verdict;
    f.refine_winner = r.refine.best.label;
  }
  f.wall_seconds = wall_seconds;
  return f;
}

// The refine's verdict, winner, candidates and accuracy check (p: the final solve's problem).
nlohmann::json refineJson(const PlanningCase& c, const RefineResult& refine, const PlanningProblem& p) {
  nlohmann::json all = nlohmann::json::array();
  for (const auto& rc : refine.all) all.push_back(candidateJson(rc));
  nlohmann::json out = {{"solver", p.formulation.kind() == BezierFormulation::Kind::Paper
                                       ? "Gauss-Newton projection onto dq = 0 (Ceres autodiff Jacobian)"
                                       : "NLopt SLSQP, exact gradients, exact limits (window maxima)"},
                        {"objective", objectiveName(c.options.refine.objective)},
                        {"equality_constraints", refine.equality_constraints},
                        {"verdict", refine.verdict},
                        {"winner", refine.best.label},
                        {"improved_on_search", refine.improved_on_search},
                        {"best", candidateJson(refine.best)},
                        {"candidates", all}};
  const AccuracyCheck& a = refine.accuracy;
  if (a.checked)
    out["accuracy_check"] = {{"passed", a.passed}, {"rounds", a.rounds}, {"steps", a.steps},
                             {"quadrature_panels", a.panels}, {"objective_discrete", a.objective_discrete},
                             {"objective_reference", a.objective_reference},
                             {"constraint_norm_reference", a.constraint_norm_reference},
                             {"reference", "cvode-adams rtol 1e-12"}};
  return out;
}

}  // namespace

// The collision check of a plan (docs/collision.md): the smallest distance of the case's pairs at
// kCollisionCheckStep sampling, the base pose from the reference integration (CVODE Adams, rtol
// 1e-12) at every sample; the same for the straight line, the planner's starting point.
constexpr double kCollisionCheckStep = 1e-3;  // s
constexpr int kMaxCollisionSamples = 200001;  // beyond T = 200 s the step grows

std::vector<double> collisionCheckTimes(double T) {
  const int samples = static_cast<int>(std::min<double>(kMaxCollisionSamples, std::ceil(T / kCollisionCheckStep) + 1));
  std::vector<double> times(samples);
  for (int k = 0; k < samples; ++k) times[k] = k + 1 == samples ? T : T * k / (samples - 1);
  return times;
}

Clearance denseClearance(const PlanningProblem& p, const Eigen::VectorXd& x, const std::vector<double>& times) {
  const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
  std::vector<BasePose<double>> poses(times.size(), p.base_initial);
  if (p.collision->hasObstaclePairs() && p.mode == BaseMode::Free)
    poses = integrateBasePose(p.model(), traj, p.mode, p.base_initial, referenceIntegratorSettings(), times).pose;
  return minimumClearance(p, traj, times, poses);
}

nlohmann::json clearanceJson(const PlanningProblem& p, const Clearance& c) {
  return {{"distance_m", c.distance}, {"pair", c.pair >= 0 ? nlohmann::json(p.collision->pairs()[c.pair].name) : nlohmann::json(nullptr)},
          {"time_s", c.time}};
}

PlanReport analyzePlan(const PlanningCase& c, const PlanResult& r, double wall_seconds) {
  // The refine's discretization of the final solve (the accuracy check may have refined it).
  PlanningProblem p = c.refine_problem;
  if (r.refine.accuracy.checked) {
    p.integrator.steps = r.refine.accuracy.steps;
    p.quadrature.panels = r.refine.accuracy.panels;
  }
  const RobotModel& model = *c.robot;
  const Eigen::MatrixXd P = p.formulation.controlPoints(r.x.data());
  const BezierTrajectory<double> traj(P, p.T);
  // The reported trajectory: CVODE Adams at rtol 1e-12 (the integrator study's most accurate
  // setting), dense output at kReportSamples.
  const IntegratorSettings fine = referenceIntegratorSettings();
  std::vector<double> samples(kReportSamples);
  for (int k = 0; k < kReportSamples; ++k) samples[k] = p.T * k / (kReportSamples - 1);
  const BasePoseSolution sol = integrateBasePose(model, traj, p.mode, p.base_initial, fine, samples);
  const DriftMeasures drift = driftMeasures(model, traj, sol);
  const CostTerms<double> terms = evaluateCostTerms(p, r.x.data());
  // The reported costs: the reference integration's (CVODE, error-controlled quadrature).
  PlanningProblem reference = p;
  reference.integrator = fine;
  const CostTerms<double> reference_terms = evaluateCostTerms(reference, r.x.data());
  const CostTerms<double> search_terms = evaluateCostTerms(c.search_problem, r.search.best.x.data());
  Eigen::VectorXd qT(model.nq()), qdT(model.nq()), qddT(model.nq());
  traj.evaluate(p.T, &qT, &qdT, &qddT);
  const LimitMargins margins = exactLimitMargins(traj, p.limits);
  const std::vector<TorquePeak> torque_peaks = torquePeaks(model, traj, p.mode);
  const bool respected = margins.respected() && torqueLimitExcess(torque_peaks, p.limits) == 0;
  const nlohmann::json refine_json = c.options.refine.enabled ? refineJson(c, r.refine, p) : nlohmann::json(nullptr);
  const BasePose<double>& xf = sol.pose.back();
  nlohmann::json summary = {
      {"case", c.name},
      {"inputs", c.echo},
      {"T_s", p.T},
      {"degree", traj.degree()},
      {"formulation", p.formulation.kind() == BezierFormulation::Kind::Paper ? "paper" : "general"},
      {"control_points_rad", rowsOf(P)},
      {"q_final_deg", toStd(qT, kDegPerRad)},
      {"dq_deg", toStd(terms.dq, kDegPerRad)},
      {"qdot_final_deg_s", toStd(qdT, kDegPerRad)},
      {"qddot_final_deg_s2", toStd(qddT, kDegPerRad)},
      {"base_final", poseJson(xf)},
      {"base_disturbance", baseDisturbanceJson(sol, p.base_initial)},
      {"base_final_to_desired", p.base_desired ? baseToDesiredJson(xf, *p.base_desired) : nlohmann::json(nullptr)},
      {"cost", costWithIntegrator(reference_terms, p, {{"method", "cvode-adams"}, {"rtol", fine.rtol}, {"atol", fine.atol}})},
      {"cost_refine_discretization",
       costWithIntegrator(terms, p, {{"method", integratorName(p.integrator.kind)}, {"steps", p.integrator.steps},
                                     {"quadrature_panels", p.quadrature.panels}})},
      {"cost_search_discretization", costTermsJson(search_terms, c.search_problem)},
      {"limits", {{"respected", respected}, {"joints", exactLimitsJson(margins, p.limits)}}},
      {"search", {{"algorithm", c.echo["search"]["algorithm"]}, {"iterations", r.search.iterations},
                  {"stop_reason", stopReasonName(r.search.reason)}, {"evaluations", r.search.evaluations},
                  {"best_objective", r.search.best.score.value}, {"best_violation", r.search.best.score.violation},
                  {"warnings", r.search.warnings}}},
      {"refine", refine_json},
      {"report_integration", {{"integrator", "cvode-adams"}, {"rtol", fine.rtol}, {"atol", fine.atol},
                              {"system_com_drift_m", p.mode == BaseMode::Free ? nlohmann::json(drift.com_drift) : nlohmann::json(nullptr)},
                              {"quaternion_norm_drift", drift.quaternion_norm_drift}}},
      {"joint_torques", jointTorquesJson(model, traj, p.mode, samples, torque_peaks, p.limits)},
      {"robot_warnings", c.robot_warnings},
      // What a viewer needs to draw the plan (scripts/view_case.py): the robot as loaded.
      {"robot_file", std::filesystem::absolute(c.robot_path).lexically_normal().string()},
      {"end_effector_frame", model.end_effector_frame},
      {"wall_time_s", {{"search", r.search_seconds}, {"refine", r.refine_seconds}, {"total", wall_seconds}}}};

  PlanFigures fig = figuresOf(c, r, reference_terms, xf, respected, wall_seconds);
  if (p.collision) {
    const std::vector<double> times = collisionCheckTimes(p.T);
    const Clearance plan = denseClearance(p, r.x, times),
                    straight = denseClearance(p, p.formulation.straightLineDecision(), times);
    fig.clearance_m = plan.distance;
    fig.collision_margin_m = p.collision_margin;
    summary["collision"] = {{"margin_m", p.collision_margin},
                            {"pairs", p.collision->pairs().size()},
                            {"check", {{"step_s", times[1]},
                                       {"base_pose", "cvode-adams, rtol 1e-12"}}},
                            {"minimum", clearanceJson(p, plan)},
                            {"straight_line", clearanceJson(p, straight)},
                            {"respected", plan.distance >= p.collision_margin}};
  }
  if (c.end_effector) {
    fig.end_effector = endEffectorFinal(model, *c.end_effector, qT, xf);
    nlohmann::json e = c.echo["end_effector"];  // the target as read, then where the plan ends
    e["final"] = fig.end_effector->toJson();
    e["ee_error_refine_discretization"] = {{"position_m", terms.ee_error.head<3>().norm()},
                                           {"attitude_deg", terms.ee_error.tail<3>().norm() * kDegPerRad}};
    summary["end_effector"] = e;
  }
  checkFinite(summary, "");
  std::vector<RefineProgress> refine_log;  // the winner's, when it was refined
  if (c.options.refine.enabled && r.refine.best.refined) refine_log = r.refine.best.history;
  return PlanReport{std::move(fig), std::move(summary), traj, sol, r.search.history, std::move(refine_log)};
}

// planCase without the translation of integrator failures.
static PlanReport planCaseUnchecked(const PlanningCase& c) {
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = plan(c.search_problem, c.refine_problem, c.options);
  PlanReport report = analyzePlan(c, r, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (c.end_effector && c.end_effector->constrain != EndEffectorTarget::Constrain::None) {
    // The naive baseline: fixed-base inverse kinematics of the target as q^f, the same planner,
    // and the end effector measured after the real free-floating motion.
    const PlanningCase naive = naiveBaselineCase(c);
    const auto t1 = std::chrono::steady_clock::now();
    const PlanResult nr = plan(naive.search_problem, naive.refine_problem, naive.options);
    const PlanReport nrep = analyzePlan(naive, nr, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    const nlohmann::json& ns = nrep.summary;
    const PlanFigures& nf = nrep.figures;
    report.figures.naive_end_effector = nf.end_effector;
    report.summary["end_effector"]["naive"] = {
        {"what", "fixed-base inverse kinematics of the target as q^f, then the same planner"},
        {"q_final_deg", ns["q_final_deg"]},
        {"final", nf.end_effector->toJson()},
        {"base_disturbance", ns["base_disturbance"]},
        {"cost", {{"gamma1", nf.gamma1}, {"total", nf.cost_total}}},
        {"limits_respected", nf.limits_respected},
        {"wall_time_s", nf.wall_seconds}};
  }
  return report;
}

PlanReport planCase(const PlanningCase& c) {
  try {
    return planCaseUnchecked(c);
  } catch (const IntegrationError& e) {
    // The integrator's own text names no input: say which file's settings led there.
    throw InputError(c.source + ": the base-pose integration failed (check T_s, integrator and limits): " + e.what());
  } catch (const RefineNonFiniteError& e) {
    // Every input is finite (the parser and scaleProblem check), so a product overflowed: a
    // weight, or masses so large that their products do (a study's body.I.mass of 1e100).
    throw InputError(c.source + ": cost: " + e.what() +
                     ": a weight (cost.gamma1, gamma2, M1, M2, constraints.w_dq, w_base_angle, w_base_position, "
                     "w_ee_angle, w_ee_position, w_limits) or the robot's masses and inertias too large for doubles?");
  }
}

std::string PlanReport::brief() const {
  const PlanFigures& f = figures;
  char head[160];
  std::snprintf(head, sizeof head, ": Gamma = %.6g, search %d iterations (", f.cost_total, f.search_iterations);
  char dq[64];
  std::snprintf(dq, sizeof dq, "), dq max %.3g deg, final base rpy ", f.dq_max_deg);
  const Vec3<double>& rpy = f.base_final_rpy_deg;
  std::string out = f.case_name + head + f.stop_reason + dq + nlohmann::json{rpy.x(), rpy.y(), rpy.z()}.dump() +
                    " deg, limits " + (f.limits_respected ? "respected" : "VIOLATED");
  if (f.refined) out += ", " + f.refine_verdict + " (winner: " + f.refine_winner + ")";
  if (f.clearance_m) {
    char clearance[96];
    std::snprintf(clearance, sizeof clearance, ", clearance %.4g m%s", *f.clearance_m,
                  *f.clearance_m >= f.collision_margin_m ? "" : " (below the collision margin)");
    out += clearance;
  }
  if (f.end_effector) {
    char ee[160];
    std::snprintf(ee, sizeof ee, ", end effector %.3g m / %.3g deg from the target", f.end_effector->position_error_m,
                  f.end_effector->attitude_error_deg);
    out += ee;
    if (f.naive_end_effector) {
      std::snprintf(ee, sizeof ee, " (naive baseline: %.3g m / %.3g deg)", f.naive_end_effector->position_error_m,
                    f.naive_end_effector->attitude_error_deg);
      out += ee;
    }
  }
  char tail[32];
  std::snprintf(tail, sizeof tail, ", %.3f s", f.wall_seconds);
  return out + tail;
}

}  // namespace aerom
