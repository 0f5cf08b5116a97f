// `aerom plan` (search then refine, written atomically) and `aerom cost` (terms of a given trajectory).
#include <unistd.h>

#include <chrono>
#include <mutex>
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
  // Progress on stderr: one rewritten line on a terminal, plain newline-terminated lines otherwise
  // (a log file gets a line every 25 search iterations and every 25 refine evaluations).
  const bool tty = ::isatty(2) != 0;
  std::mutex progress_mutex;
  if (!a.quiet) {
    auto progress = [t0, tty, name = c.name](const IterationRecord& r) {
      if (!tty && r.iteration % 25 != 0 && r.iteration != 1) return;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "%s%s: search iteration %4d  best %.10g  %.0f evals/s%s", tty ? "\r" : "", name.c_str(),
                   r.iteration, r.best, s > 0 ? r.evaluations / s : 0.0, tty ? "   " : "\n");
    };
    c.options.hpso.common.progress = c.options.pso.common.progress = c.options.ga.common.progress = progress;
    c.options.refine.progress = [tty, name = c.name, &progress_mutex](const RefineProgress& r) {
      if (!tty && r.evaluation % 25 != 0 && r.evaluation != 1) return;
      std::lock_guard<std::mutex> lock(progress_mutex);
      std::fprintf(stderr, "%s%s: refine candidate %d/%d  %s  evaluation %4d  objective %.10g  violation %.3g%s",
                   tty ? "\r" : "", name.c_str(), r.candidate + 1, r.candidates, r.phase.c_str(), r.evaluation,
                   r.objective, r.constraint_violation, tty ? "   " : "\n");
    };
  }
  const PlanResult r = plan(*c.problem, c.options);
  if (!a.quiet && tty) std::fprintf(stderr, "\n");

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
  // Eq. (19) at the exact extrema, with the margins to each limit (limit - peak, negative = violated).
  const LimitMargins margins = exactLimitMargins(traj, p.limits);
  nlohmann::json limits = nlohmann::json::array();
  for (const auto& j : margins.joints) {
    const int i = j.joint;
    limits.push_back({{"joint", i + 1}, {"q_range_deg", {j.q.lo * kDeg, j.q.hi * kDeg}},
                      {"peak_qdot_deg_s", j.qdot.absMax() * kDeg}, {"peak_qddot_deg_s2", j.qddot.absMax() * kDeg},
                      {"peak_qdot_over_limit", j.qdot.absMax() / p.limits.qdot_max[i]},
                      {"peak_qddot_over_limit", j.qddot.absMax() / p.limits.qddot_max[i]},
                      {"margin_q_deg", std::min(j.margin_q_low, j.margin_q_high) * kDeg},
                      {"margin_qdot_deg_s", j.margin_qdot * kDeg}, {"margin_qddot_deg_s2", j.margin_qddot * kDeg},
                      {"respected", j.respected()}});
  }
  const bool respected = margins.respected();
  std::vector<std::vector<double>> cp(n);
  for (int i = 0; i < n; ++i) cp[i].resize(P.cols());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < P.cols(); ++j) cp[i][j] = P(i, j);

  nlohmann::json refine_json = nullptr;
  if (c.options.refine.enabled) {
    auto candidateJson = [](const RefinedCandidate& rc) {
      return nlohmann::json{{"start", rc.label}, {"refined", rc.refined}, {"status", rc.status},
                            {"feasible", rc.feasible}, {"objective", rc.objective}, {"gamma", rc.gamma},
                            {"constraint_norm", rc.constraint_norm}, {"limit_violation_exact", rc.limit_violation},
                            {"violation", rc.violation}, {"evaluations", rc.evaluations}, {"solves", rc.solves},
                            {"limit_rows", rc.limit_rows}, {"closest_approach", rc.closest_approach},
                            {"seconds", rc.seconds}};
    };
    nlohmann::json all = nlohmann::json::array();
    for (const auto& rc : r.refine.all) all.push_back(candidateJson(rc));
    const auto& b = r.refine.best;
    refine_json = {{"solver", p.formulation.kind() == BezierFormulation::Kind::Paper
                                  ? "Gauss-Newton projection onto dq = 0 (Ceres autodiff Jacobian)"
                                  : "NLopt SLSQP, exact gradients (autodiff), exact limits by exchange"},
                   {"objective", objectiveName(c.options.refine.objective)},
                   {"equality_constraints", r.refine.equality_constraints},
                   {"verdict", r.refine.verdict},
                   {"winner", b.label},
                   {"improved_on_search", r.refine.improved_on_search},
                   {"best", candidateJson(b)},
                   {"candidates", all}};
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
      {"base_final_to_desired", p.base_desired
           ? nlohmann::json{{"attitude_error_deg",
                             logSO3<double>(Mat3<double>(p.base_desired->attitude.normalized().toRotationMatrix().transpose() *
                                                         xf.attitude.normalized().toRotationMatrix())).norm() * kDeg},
                            {"position_error_m", (xf.position - p.base_desired->position).norm()},
                            {"integrator", "cvode-adams rtol 1e-12 (the reported trajectory)"}}
           : nlohmann::json(nullptr)},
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
  std::printf("%s: Gamma = %.6g, search %d iterations (%s), dq max %.3g deg, final base rpy %s deg, limits %s%s, "
              "%.3f s -> %s\n",
              c.name.c_str(), terms.objective(), r.search.iterations, stopReasonName(r.search.reason).c_str(),
              terms.dq.cwiseAbs().maxCoeff() * kDeg, rpy.dump().c_str(), respected ? "respected" : "VIOLATED",
              refine_json.is_null() ? "" : (", " + refine_json["verdict"].get<std::string>() + " (winner: " +
                                            refine_json["winner"].get<std::string>() + ")").c_str(),
              total_s, a.out.c_str());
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
