// `aerom plan` (search then refine, written atomically) and `aerom cost` (terms of a given trajectory).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "case_file.hpp"
#include "commands.hpp"
#include "io.hpp"
#include "reports.hpp"
#include "trajectory_file.hpp"

namespace aerom::app {
namespace {

constexpr double kDeg = 180.0 / M_PI;

std::vector<double> toStd(const Eigen::VectorXd& v, double scale = 1.0) {
  std::vector<double> out(v.size());
  for (int i = 0; i < v.size(); ++i) out[i] = v[i] * scale;
  return out;
}

nlohmann::json termsJson(const CostTerms<double>& t, const PlanningProblem& p) {
  return {{"gamma1", t.gamma1},
          {"gamma2", t.gamma2},
          {"total", t.objective()},
          {"norm", normName(p.norm)},
          {"dq_deg", toStd(t.dq, kDeg)},
          {"base_error", {{"position_m", toStd(t.base_error.head<3>())}, {"attitude_deg", toStd(t.base_error.tail<3>(), kDeg)}}},
          {"limit_violation_hull", {{"q_rad", t.limit_violation[0]}, {"qdot_rad_s", t.limit_violation[1]},
                                    {"qddot_rad_s2", t.limit_violation[2]}}}};
}

struct PlanArgs {
  std::string case_path, out;
  bool quiet = false;
  int threads = 0;
  long seed = -1;
};

void planCase(const PlanArgs& a) {
  CaseFile c = readCaseFile(a.case_path);
  if (a.threads > 0) c.options.hpso.common.threads = c.options.pso.common.threads = c.options.ga.common.threads = a.threads;
  if (a.seed >= 0)
    c.options.hpso.common.seed = c.options.pso.common.seed = c.options.ga.common.seed = static_cast<std::uint64_t>(a.seed);
  if (!a.quiet)
    for (const auto& w : c.robot_warnings) std::cerr << "warning: " << w << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  if (!a.quiet) {
    auto progress = [t0, name = c.name](const IterationRecord& r) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "\r%s: iteration %4d  best %.10g  %.0f evals/s   ", name.c_str(), r.iteration, r.best,
                   s > 0 ? r.evaluations / s : 0.0);
    };
    c.options.hpso.common.progress = c.options.pso.common.progress = c.options.ga.common.progress = progress;
  }
  const PlanResult r = plan(*c.problem, c.options);
  if (!a.quiet) std::fprintf(stderr, "\n");

  const PlanningProblem& p = *c.refine_problem;
  const RobotModel& model = *c.robot;
  const int n = model.nq();
  const Eigen::MatrixXd P = p.formulation.controlPoints(r.x.data());
  const BezierTrajectory<double> traj(P, p.T);

  // The reported trajectory: CVODE Adams at rtol 1e-12 (the integrator study's most accurate
  // setting), dense output at 401 samples.
  IntegratorSettings fine;
  fine.kind = IntegratorKind::CvodeAdams;
  fine.rtol = 1e-12;
  fine.atol = 1e-14;
  fine.max_steps = 1000000;
  std::vector<double> samples(401);
  for (int k = 0; k < 401; ++k) samples[k] = p.T * k / 400;
  const BasePoseSolution sol = integrateBasePose(model, traj, p.mode, p.base_initial, fine, samples);
  const DriftMeasures drift = driftMeasures(model, traj, sol);
  const Mat3<double> R0 = p.base_initial.attitude.toRotationMatrix();
  double peak_att = 0, peak_pos = 0;
  for (const auto& x : sol.pose) {
    peak_att = std::max(peak_att, logSO3<double>(Mat3<double>(R0.transpose() * x.attitude.normalized().toRotationMatrix())).norm());
    peak_pos = std::max(peak_pos, (x.position - p.base_initial.position).norm());
  }
  const CostTerms<double> terms = evaluateCostTerms(p, r.x.data());
  const CostTerms<double> search_terms = evaluateCostTerms(*c.problem, r.search.best.x.data());

  Eigen::VectorXd qT(n), qdT(n), qddT(n);
  traj.evaluate(p.T, &qT, &qdT, &qddT);
  nlohmann::json limits = nlohmann::json::array();
  bool respected = true;
  for (int i = 0; i < n; ++i) {
    const auto b = traj.exactBounds(i);
    const double qd_ratio = b.qdot.absMax() / p.limits.qdot_max[i], qdd_ratio = b.qddot.absMax() / p.limits.qddot_max[i];
    const bool ok = b.q.lo >= p.limits.q_min[i] && b.q.hi <= p.limits.q_max[i] && qd_ratio <= 1 && qdd_ratio <= 1;
    respected = respected && ok;
    limits.push_back({{"joint", i + 1}, {"q_range_deg", {b.q.lo * kDeg, b.q.hi * kDeg}},
                      {"peak_qdot_over_limit", qd_ratio}, {"peak_qddot_over_limit", qdd_ratio}, {"respected", ok}});
  }
  std::vector<std::vector<double>> cp(n);
  for (int i = 0; i < n; ++i) cp[i].resize(P.cols());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < P.cols(); ++j) cp[i][j] = P(i, j);

  nlohmann::json refine_json = nullptr;
  if (c.options.refine.enabled) {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& rc : r.refine.all)
      all.push_back({{"initial_cost", rc.initial_cost}, {"final_cost", rc.final_cost}, {"iterations", rc.iterations},
                     {"outer_iterations", rc.outer_iterations}, {"termination", rc.termination},
                     {"constraint_norm", rc.constraint_norm}, {"objective", rc.objective},
                     {"violation", rc.violation}, {"limit_violation_exact", rc.limit_violation}});
    const auto& b = r.refine.best;
    refine_json = {{"initial_cost", b.initial_cost}, {"final_cost", b.final_cost}, {"iterations", b.iterations},
                   {"outer_iterations", b.outer_iterations}, {"termination", b.termination},
                   {"constraint_norm", b.constraint_norm}, {"objective", b.objective}, {"candidates", all}};
  }
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const BasePose<double>& xf = sol.pose.back();
  nlohmann::json summary = {
      {"case", c.name},
      {"inputs", c.echo},
      {"T_s", p.T},
      {"degree", traj.degree()},
      {"formulation", p.formulation.kind() == BezierFormulation::Kind::Paper ? "paper" : "general"},
      {"control_points_rad", cp},
      {"q_final_deg", toStd(qT, kDeg)},
      {"dq_deg", toStd(terms.dq, kDeg)},
      {"qdot_final_deg_s", toStd(qdT, kDeg)},
      {"qddot_final_deg_s2", toStd(qddT, kDeg)},
      {"base_final", poseJson(xf)},
      {"base_disturbance", {{"peak_attitude_deg", peak_att * kDeg}, {"peak_position_m", peak_pos},
                            {"final_attitude_deg", logSO3<double>(Mat3<double>(R0.transpose() * xf.attitude.normalized().toRotationMatrix())).norm() * kDeg},
                            {"final_position_m", (xf.position - p.base_initial.position).norm()}}},
      {"cost", termsJson(terms, p)},
      {"cost_search_discretization", termsJson(search_terms, *c.problem)},
      {"limits", {{"respected", respected}, {"joints", limits}}},
      {"search", {{"algorithm", c.echo["search"]["algorithm"]}, {"iterations", r.search.iterations},
                  {"stop_reason", stopReasonName(r.search.reason)}, {"evaluations", r.search.evaluations},
                  {"best_objective", r.search.best.score.value}, {"best_violation", r.search.best.score.violation},
                  {"warnings", r.search.warnings}}},
      {"refine", refine_json},
      {"report_integration", {{"integrator", "cvode-adams"}, {"rtol", fine.rtol}, {"atol", fine.atol},
                              {"system_com_drift_m", p.mode == BaseMode::Free ? nlohmann::json(drift.com_drift) : nlohmann::json(nullptr)},
                              {"quaternion_norm_drift", drift.quaternion_norm_drift}}},
      {"robot_warnings", c.robot_warnings},
      {"wall_time_s", {{"search", r.search_seconds}, {"refine", r.refine_seconds}, {"total", total_s}}}};

  std::ostringstream conv;
  conv << "iteration,best,mean,diversity,evaluations\n";
  for (const auto& h : r.search.history)
    conv << h.iteration << ',' << formatDouble(h.best) << ',' << formatDouble(h.mean) << ','
         << formatDouble(h.diversity) << ',' << h.evaluations << '\n';
  OutputDir out(a.out);
  out.add("summary.json", summary.dump(2) + "\n");
  out.add("trajectory.csv", trajectoryCsv(model, traj, sol));
  out.add("convergence.csv", conv.str());
  out.commit();
  const auto rpy = summary["base_final"]["rpy_deg"];
  std::printf("%s: Gamma = %.6g, search %d iterations (%s), dq max %.3g deg, final base rpy %s deg, %.3f s -> %s\n",
              c.name.c_str(), terms.objective(), r.search.iterations, stopReasonName(r.search.reason).c_str(),
              terms.dq.cwiseAbs().maxCoeff() * kDeg, rpy.dump().c_str(), total_s, a.out.c_str());
}

void costOf(const std::string& robot, const std::string& traj_path, const std::string& case_path) {
  CaseFile c = readCaseFile(case_path, robot);
  const TrajectoryFile tf = readTrajectoryFile(traj_path, c.robot->nq());
  const PlanningProblem& p = *c.refine_problem;
  if (tf.trajectory.degree() != p.formulation.degree())
    throw InputError(traj_path + ": degree: " + std::to_string(tf.trajectory.degree()) + ", the case's formulation has " +
                     std::to_string(p.formulation.degree()));
  if (std::abs(tf.trajectory.duration() - p.T) > 1e-12 * p.T)
    throw InputError(traj_path + ": T: " + std::to_string(tf.trajectory.duration()) + " s, the case has " + std::to_string(p.T));
  const Eigen::VectorXd x = p.formulation.decisionFromControlPoints(tf.trajectory.controlPoints());
  if ((p.formulation.controlPoints(x.data()) - tf.trajectory.controlPoints()).cwiseAbs().maxCoeff() > 0)
    throw InputError(traj_path + ": control_points: not of the case's formulation (pinned points differ from q0/qf)");
  const CostTerms<double> t = evaluateCostTerms(p, x.data());
  const Fitness f = evaluateFitness(p, c.options.fitness, x.data());
  std::printf("Gamma_1     %.12g\nGamma_2     %.12g\nGamma       %.12g   (norm: %s)\n", t.gamma1, t.gamma2,
              t.objective(), normName(p.norm).c_str());
  std::printf("dq (deg)   ");
  for (int i = 0; i < t.dq.size(); ++i) std::printf(" %.6g", t.dq[i] * kDeg);
  std::printf("\ndchi_b      position (m) %.6g %.6g %.6g, attitude (deg) %.6g %.6g %.6g\n", t.base_error[0],
              t.base_error[1], t.base_error[2], t.base_error[3] * kDeg, t.base_error[4] * kDeg, t.base_error[5] * kDeg);
  std::printf("limits      hull violation q %.6g rad, qdot %.6g rad/s, qddot %.6g rad/s^2\n", t.limit_violation[0],
              t.limit_violation[1], t.limit_violation[2]);
  std::printf("fitness     objective %.12g + violation %.12g = %.12g\n", f.objective, f.violation, f.value);
}

}  // namespace

void registerPlanCommands(CLI::App& app) {
  static PlanArgs a;
  auto* c = app.add_subcommand("plan", "Plan a case: HPSO search, then Ceres refine; writes DIR atomically");
  c->add_option("case", a.case_path, "case file (YAML, docs/case-files.md)")->required();
  c->add_option("--out", a.out, "output folder (summary.json, trajectory.csv, convergence.csv)")->required();
  c->add_flag("--quiet", a.quiet, "no progress line");
  c->add_option("--threads", a.threads, "override search.threads")->check(CLI::PositiveNumber);
  c->add_option("--seed", a.seed, "override search.seed")->check(CLI::NonNegativeNumber);
  c->callback([] { planCase(a); });

  static std::string robot, traj, case_path;
  auto* k = app.add_subcommand("cost", "Print each cost term of a trajectory under a case's definitions");
  k->add_option("--robot", robot, "robot URDF (default: the case's)");
  k->add_option("--trajectory", traj, "TRAJ.json")->required();
  k->add_option("--case", case_path, "case file (YAML)")->required();
  k->callback([] { costOf(robot, traj, case_path); });
}

}  // namespace aerom::app
