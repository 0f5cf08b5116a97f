// analyzePlan, planCase: the plan report's figures (see planning.hpp, planning/plan_report.hpp).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "aerom/planning.hpp"

namespace aerom {
namespace {

// What measured a problem's cost terms: CVODE's tolerances, or a fixed-step method's steps and
// the quadrature's panels.
IntegrationUsed integrationUsed(const PlanningProblem& p) {
  if (isFixedStep(p.integrator.kind))
    return {integratorName(p.integrator.kind), {}, {}, p.integrator.steps, p.quadrature.panels};
  return {integratorName(p.integrator.kind), p.integrator.rtol, p.integrator.atol, {}, {}};
}

// The joint torques over the report's samples (cost/dynamics.hpp): each joint's peak |tau| and
// when, and the energy balance |tau . qdot - dK/dt - dV/dt| at its worst, relative to
// sum |tau_i qdot_i|.
// The exact peaks (torquePeaks: samples polished by Brent) and, with torque limits, each joint's
// limit and margin (limit - exact peak; none for a joint without a limit).
JointTorqueReport jointTorqueReport(const RobotModel& model, const BezierTrajectory<double>& traj, BaseMode mode,
                                    const Vec3<double>& gravity, const Vec3<double>& gravity_base,
                                    const std::vector<double>& samples, const std::vector<TorquePeak>& exact,
                                    const JointLimits& limits) {
  const int n = model.nq();
  JointTorqueReport out;
  char field[160];
  std::snprintf(field, sizeof field, "fixed-base inverse dynamics, gravity [%.10g, %.10g, %.10g] m/s^2 (inertial)",
                gravity.x(), gravity.y(), gravity.z());
  out.model = mode == BaseMode::Free ? "free-floating inverse dynamics: zero momentum, no external force, no gravity"
              : gravity.isZero(0)    ? "fixed-base inverse dynamics, no gravity"
                                     : field;
  out.peak_abs_Nm.assign(n, 0.0);
  out.peak_time_s.assign(n, 0.0);
  VecX<double> q(n), qd(n), qdd(n);
  for (double t : samples) {
    traj.evaluate(t, &q, &qd, &qdd);
    const JointTorques jt = jointTorques(model, q, qd, qdd, mode, gravity_base);
    for (int i = 0; i < n; ++i)
      if (std::abs(jt.tau[i]) > out.peak_abs_Nm[i]) {
        out.peak_abs_Nm[i] = std::abs(jt.tau[i]);
        out.peak_time_s[i] = t;
      }
    const double scale = (jt.tau.array() * qd.array()).abs().sum();
    if (scale > 0)
      out.energy_balance_max_relative =
          std::max(out.energy_balance_max_relative,
                   std::abs(jt.power - jt.kinetic_energy_rate - jt.potential_energy_rate) / scale);
  }
  for (int i = 0; i < n; ++i) {
    out.exact_peak_abs_Nm.push_back(exact[i].peak_abs);
    out.exact_peak_time_s.push_back(exact[i].time);
  }
  if (limits.hasTorqueLimits()) {
    for (int i = 0; i < n; ++i) {
      const bool limited = std::isfinite(limits.torque_max[i]);
      out.limit_Nm.push_back(limited ? std::optional<double>(limits.torque_max[i]) : std::nullopt);
      out.margin_Nm.push_back(limited ? std::optional<double>(limits.torque_max[i] - exact[i].peak_abs) : std::nullopt);
    }
    out.respected = torqueLimitExcess(exact, limits) == 0;
  }
  return out;
}

// Eq. (19) at the exact extrema, with the margins to each limit (limit - peak, negative = violated).
std::vector<JointLimitReport> jointLimitReports(const LimitMargins& margins, const JointLimits& L) {
  std::vector<JointLimitReport> out;
  for (const auto& j : margins.joints) {
    const int i = j.joint;
    JointLimitReport r;
    r.joint = i + 1;
    r.q_range_deg = {{j.q.lo * kDegPerRad, j.q.hi * kDegPerRad}};
    r.peak_qdot_deg_s = j.qdot.absMax() * kDegPerRad;
    r.peak_qddot_deg_s2 = j.qddot.absMax() * kDegPerRad;
    r.peak_qdot_over_limit = j.qdot.absMax() / L.qdot_max[i];
    r.peak_qddot_over_limit = j.qddot.absMax() / L.qddot_max[i];
    const double margin_q = std::min(j.margin_q_low, j.margin_q_high);  // inf: no position limit
    if (std::isfinite(margin_q)) r.margin_q_deg = margin_q * kDegPerRad;
    r.margin_qdot_deg_s = j.margin_qdot * kDegPerRad;
    r.margin_qddot_deg_s2 = j.margin_qddot * kDegPerRad;
    r.respected = j.respected();
    out.push_back(r);
  }
  return out;
}

// The reported trajectory's samples (CVODE dense output), uniform over [0, T].
constexpr int kReportSamples = 401;

// The base's peak and final deviation from its initial pose over the reported samples.
BaseDisturbance baseDisturbance(const BasePoseSolution& sol, const BasePose<double>& initial) {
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
  return {peak_att * kDegPerRad, peak_pos, angle(xf) * kDegPerRad, (xf.position - initial.position).norm()};
}

BaseToDesired baseToDesired(const BasePose<double>& xf, const BasePose<double>& desired) {
  return {logSO3<double>(Mat3<double>(desired.attitude.normalized().toRotationMatrix().transpose() *
                                      xf.attitude.normalized().toRotationMatrix())).norm() * kDegPerRad,
          (xf.position - desired.position).norm()};
}

// The refine's verdict, winner, candidates and accuracy check (p: the final solve's problem).
RefineReport refineReport(const PlanningCase& c, const RefineResult& refine, const PlanningProblem& p) {
  RefineReport out;
  out.solver = p.formulation.kind() == BezierFormulation::Kind::Paper
                   ? "Gauss-Newton projection onto dq = 0 (Ceres autodiff Jacobian)"
                   : std::string("NLopt SLSQP, exact gradients, exact limits (window maxima)") +
                         (c.options.refine.variables == RefineOptions::Variables::Smooth
                              ? ", smooth variables (unit acceleration energy)"
                              : "");
  out.objective = objectiveName(c.options.refine.objective);
  out.equality_constraints = refine.equality_constraints;
  out.verdict = refine.verdict;
  out.winner = refine.best.label;
  out.improved_on_search = refine.improved_on_search;
  out.best = refine.best;
  out.candidates = refine.all;
  out.accuracy = refine.accuracy;
  out.certificate = refine.certificate;
  return out;
}

SearchReport searchReport(const PlanningCase& c, const SearchResult& s) {
  return {c.options.search.name(), s.iterations, stopReasonName(s.reason), s.evaluations, s.best.score.value,
          s.best.score.violation, s.warnings};
}

// The collision check of a plan and of the straight line, the planner's starting point
// (referenceClearance: 1 ms, the base pose from the reference integration).
ClearanceReport clearanceReport(const PlanningProblem& p, const Eigen::VectorXd& x) {
  const Clearance c = referenceClearance(p, x);
  return {c.distance, c.pair >= 0 ? std::optional<std::string>(p.collision->pairs()[c.pair].name) : std::nullopt, c.time};
}

CollisionReport collisionReport(const PlanningProblem& p, const Eigen::VectorXd& x) {
  CollisionReport out;
  out.margin_m = p.collision_margin;
  out.pairs = p.collision->pairs().size();
  out.check_step_s = referenceClearanceTimes(p.T)[1];
  out.minimum = clearanceReport(p, x);
  out.straight_line = clearanceReport(p, p.formulation.straightLineDecision());
  out.respected = out.minimum.distance_m >= p.collision_margin;
  return out;
}

std::vector<double> degrees(const Eigen::VectorXd& v) {
  std::vector<double> out(v.size());
  for (int i = 0; i < v.size(); ++i) out[i] = v[i] * kDegPerRad;
  return out;
}

}  // namespace

PlanReport analyzePlan(const PlanningCase& c, const PlanResult& r, double wall_seconds) {
  // The refine's discretization of the final solve (the accuracy check may have refined it).
  PlanningProblem p = c.refine_problem;
  if (r.refine.accuracy.checked) {
    p.integrator.steps = r.refine.accuracy.steps;
    p.quadrature.panels = r.refine.accuracy.panels;
  }
  const RobotModel& model = *c.robot;
  const BezierTrajectory<double> traj(p.formulation.controlPoints(r.x.data()), p.T);
  // The reported trajectory: CVODE Adams at rtol 1e-12 (the integrator study's most accurate
  // setting), dense output at kReportSamples. The reported costs are its too (error-controlled
  // quadrature).
  const IntegratorSettings fine = referenceIntegratorSettings();
  std::vector<double> samples(kReportSamples);
  for (int k = 0; k < kReportSamples; ++k) samples[k] = p.T * k / (kReportSamples - 1);
  BasePoseSolution sol = integrateBasePose(model, traj, p.mode, p.base_initial, fine, samples);
  const CostTerms<double> terms = evaluateCostTerms(p, r.x.data());
  PlanningProblem reference = p;
  reference.integrator = fine;
  Eigen::VectorXd qT(model.nq()), qdT(model.nq()), qddT(model.nq());
  traj.evaluate(p.T, &qT, &qdT, &qddT);
  const std::vector<TorquePeak> torque_peaks = torquePeaks(model, traj, p.mode, p.gravityInBase());

  PlanSummary s;
  s.case_name = c.name;
  s.inputs = c.echo;
  s.T_s = p.T;
  s.degree = traj.degree();
  s.formulation = p.formulation.kind() == BezierFormulation::Kind::Paper ? "paper" : "general";
  s.control_points_rad = traj.controlPoints();
  s.q_final_deg = degrees(qT);
  s.qdot_final_deg_s = degrees(qdT);
  s.qddot_final_deg_s2 = degrees(qddT);
  s.base_final = sol.pose.back();
  s.base_disturbance = baseDisturbance(sol, p.base_initial);
  s.base_disturbance.angle_turned_deg = baseAngleTurned(model, traj, p.mode) * kDegPerRad;
  if (p.base_desired) s.base_final_to_desired = baseToDesired(s.base_final, *p.base_desired);
  s.cost = costReport(evaluateCostTerms(reference, r.x.data()), p, integrationUsed(reference));
  s.cost_refine_discretization = costReport(terms, p, integrationUsed(p));
  s.cost_search_discretization = costReport(evaluateCostTerms(c.search_problem, r.search.best.x.data()), c.search_problem);
  s.dq_deg = s.cost_refine_discretization.dq_deg;
  const LimitMargins margins = exactLimitMargins(traj, p.limits);
  s.limits = {margins.respected() && torqueLimitExcess(torque_peaks, p.limits) == 0, jointLimitReports(margins, p.limits)};
  s.search = searchReport(c, r.search);
  if (c.options.refine.enabled) s.refine = refineReport(c, r.refine, p);
  const DriftMeasures drift = driftMeasures(model, traj, sol);
  s.report_integration = {"cvode-adams", fine.rtol, fine.atol,
                          p.mode == BaseMode::Free ? std::optional<double>(drift.com_drift) : std::nullopt,
                          drift.quaternion_norm_drift};
  s.joint_torques = jointTorqueReport(model, traj, p.mode, p.gravity, p.gravityInBase(), samples, torque_peaks, p.limits);
  s.robot_warnings = c.robot_warnings;
  s.case_warnings = c.case_warnings;
  s.robot_file = std::filesystem::absolute(c.robot_path).lexically_normal().string();
  s.end_effector_frame = model.end_effector_frame;
  s.wall_time_s = {r.search_seconds, r.refine_seconds, wall_seconds};
  if (p.collision) s.collision = collisionReport(p, r.x);
  if (c.end_effector)
    s.end_effector = EndEffectorReport{c.echo["end_effector"], endEffectorFinal(model, *c.end_effector, qT, s.base_final),
                                       terms.ee_error.head<3>().norm(),
                                       c.end_effector->has_attitude ? std::optional<double>(terms.ee_error.tail<3>().norm() * kDegPerRad)
                                                                    : std::nullopt,
                                       std::nullopt};
  s.toJson();  // checks every figure finite before anything reads the report
  std::vector<RefineProgress> refine_log;  // the winner's, when it was refined
  if (c.options.refine.enabled && r.refine.best.refined) refine_log = r.refine.best.history;
  return PlanReport{std::move(s), traj, std::move(sol), r.search.history, std::move(refine_log)};
}

// planCase without the translation of integrator failures.
static PlanReport planCaseUnchecked(const PlanningCase& c) {
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = plan(c.search_problem, c.refine_problem, c.options);
  PlanReport report = analyzePlan(c, r, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (c.end_effector && c.end_effector->constrain != EndEffectorTarget::Constrain::None && c.end_effector->naive_baseline) {
    // The naive baseline: fixed-base inverse kinematics of the target as q^f, the same planner,
    // and the end effector measured after the real free-floating motion.
    const PlanningCase naive = naiveBaselineCase(c);
    const auto t1 = std::chrono::steady_clock::now();
    const PlanResult nr = plan(naive.search_problem, naive.refine_problem, naive.options);
    const PlanReport nrep = analyzePlan(naive, nr, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
    const PlanSummary& ns = nrep.summary;
    report.summary.end_effector->naive =
        NaiveBaselineReport{ns.q_final_deg, ns.end_effector->final, ns.base_disturbance, ns.cost.gamma1,
                            ns.cost.total,  ns.limits.respected,   ns.wall_time_s.total};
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

CostIntegration costIntegrationFromName(const std::string& name) {
  if (name == "reference") return CostIntegration::Reference;
  if (name == "refine") return CostIntegration::Refine;
  if (name == "search") return CostIntegration::Search;
  throw std::invalid_argument("unknown cost integration '" + name + "' (reference, refine, search)");
}

std::string costIntegrationName(CostIntegration which) {
  switch (which) {
    case CostIntegration::Reference: return "reference";
    case CostIntegration::Refine: return "refine";
    case CostIntegration::Search: return "search";
  }
  return "?";
}

PlanningProblem costProblem(const PlanningCase& c, CostIntegration which) {
  PlanningProblem p = which == CostIntegration::Search ? c.search_problem : c.refine_problem;
  if (which == CostIntegration::Reference) p.integrator = referenceIntegratorSettings();
  return p;
}

CostReport caseCost(const PlanningCase& c, const Eigen::VectorXd& x, CostIntegration which) {
  if (x.size() != c.refine_problem.decisionSize())
    throw std::invalid_argument("caseCost: x has " + std::to_string(x.size()) + " entries, the case's decision " +
                                std::to_string(c.refine_problem.decisionSize()));
  const PlanningProblem p = costProblem(c, which);
  return costReport(evaluateCostTerms(p, x.data()), p, integrationUsed(p));
}

}  // namespace aerom
