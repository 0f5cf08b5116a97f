// `aerom plan` (search then refine, written atomically) and `aerom cost` (terms of a given trajectory).
#include <unistd.h>

#include <chrono>
#include <mutex>
#include <optional>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "io.hpp"

namespace aerom::app {
namespace {


struct PlanArgs {
  std::string case_path, out;
  std::optional<std::string> algorithm;  // given (even empty) or not
  bool quiet = false;
  bool require_feasible = false;
  std::optional<int> threads;       // given or not: the case's search.threads otherwise
  std::optional<long long> seed;    // the case's search.seed otherwise
};

void planCommand(const PlanArgs& a) {
  CaseOverrides ov;
  if (a.threads) ov.threads = *a.threads;
  if (a.seed) ov.seed = static_cast<std::uint64_t>(*a.seed);
  ov.algorithm = a.algorithm;  // an empty name is refused by the case parser, like any unknown one
  OutputDir(a.out).check();  // a refused --out is said before the plan, not after it
  PlanningCase c = loadPlanningCase(a.case_path, ov);
  // Warnings whatever --quiet says: a case no motion can respect is worth a line in any log.
  for (const auto& ws : {&c.robot_warnings, &c.case_warnings})
    for (const auto& w : *ws) std::cerr << "warning: " << w << "\n";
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
    c.options.search.common().progress = progress;
    c.options.refine.progress = [tty, name = c.name, &progress_mutex](const RefineProgress& r) {
      if (!tty && r.evaluation % 25 != 0 && r.evaluation != 1) return;
      std::lock_guard<std::mutex> lock(progress_mutex);
      std::fprintf(stderr, "%s%s: refine candidate %d/%d  %s  evaluation %4d  objective %.10g  violation %.3g%s",
                   tty ? "\r" : "", name.c_str(), r.candidate + 1, r.candidates, r.phase.c_str(), r.evaluation,
                   r.objective, r.constraint_violation, tty ? "   " : "\n");
    };
  }
  const PlanReport report = planCase(c);
  if (!a.quiet && tty) std::fprintf(stderr, "\n");

  writePlanFolder(c, report, a.out);
  std::printf("%s -> %s\n", report.summary.brief().c_str(), a.out.c_str());
  const std::string why = report.summary.infeasibility();
  if (a.require_feasible && !why.empty())
    throw NotFeasibleError(a.out + ": --require-feasible: the plan is not feasible: " + why +
                           " (the folder is written for inspection)");
}

void costOf(const std::string& robot, const std::string& traj_path, const std::string& case_path,
            CostIntegration integration) {
  CaseOverrides ov;
  ov.robot_path = robot;
  const PlanningCase c = loadPlanningCase(case_path, ov);
  const PlanningProblem& p = c.refine_problem;
  const TrajectoryFile tf = readTrajectoryFile(traj_path, c.robot->nq());
  const Eigen::VectorXd x = caseDecisionOf(tf.trajectory, p.formulation, p.T, traj_path);
  // The case defines the problem; where the file records another base mode or start (a path
  // planned for another case), the costs are still the case's, and the user is told so.
  if (tf.mode && *tf.mode != p.mode)
    std::fprintf(stderr, "aerom: note: %s: mode: %s, the case's is %s; the costs are the case's\n", traj_path.c_str(),
                 baseModeName(*tf.mode), baseModeName(p.mode));
  if ((tf.base_initial.position - p.base_initial.position).norm() > 1e-12 ||
      tf.base_initial.attitude.angularDistance(p.base_initial.attitude) > 1e-12)
    std::fprintf(stderr, "aerom: note: %s: base_initial differs from the case's base.initial; the costs are from the case's\n",
                 traj_path.c_str());
  const CostReport t = caseCost(c, x, integration);
  const Fitness f = evaluateFitness(costProblem(c, integration), c.options.fitness, x.data());
  std::string used = t.integrator->method;
  if (t.integrator->rtol) {
    char tolerances[64];
    std::snprintf(tolerances, sizeof tolerances, ", rtol %g, atol %g", *t.integrator->rtol, *t.integrator->atol);
    used += tolerances;
  }
  if (t.integrator->steps)
    used += ", " + std::to_string(*t.integrator->steps) + " steps, " + std::to_string(*t.integrator->quadrature_panels) +
            " quadrature panels";
  std::printf("integration %s (%s)\n", used.c_str(), costIntegrationName(integration).c_str());
  std::printf("Gamma_1     %.12g\nGamma_2     %.12g\nGamma       %.12g   (norm: %s)\n", t.gamma1, t.gamma2, t.total,
              t.norm.c_str());
  std::printf("dq (deg)   ");
  for (double d : t.dq_deg) std::printf(" %.6g", d);
  const Vec3<double>&pos = t.base_error_position_m, &att = t.base_error_attitude_deg;
  std::printf("\ndchi_b      position (m) %.6g %.6g %.6g, attitude (deg) %.6g %.6g %.6g\n", pos[0], pos[1], pos[2], att[0],
              att[1], att[2]);
  // The limits as `plan` decides them: at the exact extrema (the hull of the control points is
  // only a certificate, far above the curve on reshaped paths).
  const LimitMargins lm = exactLimitMargins(BezierTrajectory<double>(p.formulation.controlPoints(x.data()), p.T), p.limits);
  double margin_q = HUGE_VAL, margin_qdot = HUGE_VAL, margin_qddot = HUGE_VAL;
  for (const auto& j : lm.joints) {
    margin_q = std::min({margin_q, j.margin_q_low, j.margin_q_high});
    margin_qdot = std::min(margin_qdot, j.margin_qdot);
    margin_qddot = std::min(margin_qddot, j.margin_qddot);
  }
  std::printf("limits      %s at the exact extrema (exceedance %.6g); smallest margins q %.6g deg, qdot %.6g deg/s, "
              "qddot %.6g deg/s^2\n",
              lm.respected() ? "respected" : "VIOLATED", lm.violation, margin_q * kDegPerRad, margin_qdot * kDegPerRad,
              margin_qddot * kDegPerRad);
  std::printf("fitness     objective %.12g, violation %.12g\n", f.objective, f.violation);
}

// `aerom check`: the case read and checked as `plan` reads it (every field, the robot, the
// limits at q0 and q^f, the collision pairs, refine.starts), nothing planned, nothing written.
void checkCase(const std::string& case_path, const std::string& robot) {
  CaseOverrides ov;
  ov.robot_path = robot;
  const PlanningCase c = loadPlanningCase(case_path, ov);
  const PlanningProblem& p = c.refine_problem;
  std::printf("%s: ok: %s (%d joints), %s formulation of degree %d, %d decision variables, T %g s, %d equality "
              "constraint(s) in the refine\n",
              c.source.c_str(), c.robot_path.c_str(), c.robot->nq(),
              c.echo["trajectory"]["formulation"].get<std::string>().c_str(), p.formulation.degree(), p.decisionSize(), p.T,
              refineConstraintCount(p, c.options.refine));
  for (const auto& ws : {&c.robot_warnings, &c.case_warnings})
    for (const auto& w : *ws) std::printf("warning: %s\n", w.c_str());
  std::printf("%s\n", c.echo.dump(2).c_str());  // the inputs as used: summary.json's `inputs`
}

}  // namespace

void registerPlanCommands(CLI::App& app) {
  static PlanArgs a;
  auto* c = app.add_subcommand("plan", "Plan a case: search (HPSO by default), then the constrained refine (NLopt SLSQP); writes DIR atomically");
  c->add_option("case", a.case_path, "case file (YAML, docs/case-files.md)")->required();
  c->add_option("--out", a.out, "output folder (summary.json, trajectory.csv, trajectory.json, convergence.csv, refine_convergence.csv)")->required();
  c->add_flag("--quiet", a.quiet, "no progress lines (warnings are still printed)");
  c->add_flag("--require-feasible", a.require_feasible,
              "exit 3 unless the plan is feasible (verdict reached or within the limits, clearance at or above the "
              "margin); the folder is written either way");
  c->add_option("--threads", a.threads, "override search.threads (default: the case's)")
      ->check(CLI::Range(1, kMaxSearchThreads));
  c->add_option("--seed", a.seed, "override search.seed (default: the case's)")->check(CLI::NonNegativeNumber);
  // The names from the registry (search.hpp); the case parser refuses any other, as in a case file.
  static const std::string algorithms = [] {
    std::string all;
    for (const auto& n : searchAlgorithmNames()) all += (all.empty() ? "" : ", ") + n;
    return all;
  }();
  c->add_option("--algorithm", a.algorithm, "override search.algorithm (" + algorithms + "; default: the case's)");
  c->callback([] { planCommand(a); });

  static std::string robot, traj, case_path, integration = "reference";
  auto* k = app.add_subcommand("cost", "Print each cost term of a trajectory under a case's definitions");
  k->add_option("--robot", robot, "robot URDF (default: the case's)");
  k->add_option("--trajectory", traj, "TRAJ.json")->required();
  k->add_option("--case", case_path, "case file (YAML)")->required();
  k->add_option("--integration", integration,
                "reference: CVODE Adams at rtol 1e-12, a plan's `cost`; refine: the case's refine discretization; "
                "search: the search's (planning.hpp, CostIntegration)")
      ->check(CLI::IsMember({"reference", "refine", "search"}))
      ->capture_default_str();
  k->callback([] { costOf(robot, traj, case_path, costIntegrationFromName(integration)); });

  static std::string check_case, check_robot;
  auto* ch = app.add_subcommand("check", "Read and check a case file as plan does, print the inputs as used; plan nothing");
  ch->add_option("case", check_case, "case file (YAML, docs/case-files.md)")->required();
  ch->add_option("--robot", check_robot, "robot URDF (default: the case's)");
  ch->callback([] { checkCase(check_case, check_robot); });
}

}  // namespace aerom::app
