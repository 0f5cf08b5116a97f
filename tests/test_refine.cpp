// Tests of aerom::refine and `aerom plan`: end-to-end planning of small cases, exact end
// conditions, and bad case files.
#include <gtest/gtest.h>

#include <map>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "aerom/refine.hpp"
#include "aerom/refine/limit_scale.hpp"
#include "../refine/src/limit_windows.hpp"
#include "../refine/src/collision_windows.hpp"
#include "../refine/src/cycle_watch.hpp"
#include "../refine/src/smooth_variables.hpp"
#include "../refine/src/torque_windows.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

namespace fs = std::filesystem;

class PlanCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aerom_plan_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string writeCase(const std::string& body) {
    const fs::path p = dir_ / "case.yaml";
    std::ofstream(p) << "robot: " << test::paperRobotPath() << "\n" << body;
    return p.string();
  }
  static nlohmann::json readJson(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return nlohmann::json::parse(s.str());
  }
  fs::path dir_;
};

using test::kSmallCase;

TEST_F(PlanCli, SmallCaseEndToEnd) {
  const std::string c = writeCase(kSmallCase);
  const fs::path out = dir_ / "out";
  const auto r = test::runAerom("plan " + c + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"summary.json", "trajectory.csv", "convergence.csv"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto s = readJson(out / "summary.json");
  EXPECT_EQ(s["case"], "small");
  EXPECT_EQ(s["formulation"], "paper");
  EXPECT_EQ(s["degree"], 5);
  // Paper formulation: refine lands exactly on q_f (dq = x - q_f = 0 in floating point); the
  // requirement is |dq| < 1e-12 deg.
  for (const auto& v : s["dq_deg"]) EXPECT_LT(std::abs(v.get<double>()), 1e-12);
  // Zero end velocities and accelerations, exactly (P3 = P4 = P5).
  for (const auto& v : s["qdot_final_deg_s"]) EXPECT_EQ(v.get<double>(), 0.0);
  for (const auto& v : s["qddot_final_deg_s2"]) EXPECT_EQ(v.get<double>(), 0.0);
  EXPECT_TRUE(s["limits"]["respected"].get<bool>());
  EXPECT_GT(s["cost"]["gamma1"].get<double>(), 0.0);
  EXPECT_GT(s["cost"]["gamma2"].get<double>(), 0.0);
  EXPECT_EQ(s["search"]["evaluations"].get<long>(), 6L * 16);
  // The base really moved (free-floating), and the reported integration kept the CoM fixed.
  EXPECT_GT(s["base_disturbance"]["peak_attitude_deg"].get<double>(), 0.1);
  // The path is at least as long as the farthest it gets from the start (on SO(3)).
  EXPECT_GE(s["base_disturbance"]["angle_turned_deg"].get<double>(),
            s["base_disturbance"]["peak_attitude_deg"].get<double>() * (1 - 1e-9));
  EXPECT_LT(s["report_integration"]["system_com_drift_m"].get<double>(), 1e-9);
}

TEST_F(PlanCli, BadCaseFilesNameTheFieldAndLeaveNothing) {
  struct Bad {
    std::string edit_from, edit_to, field;
  };
  const std::vector<Bad> cases = {
      {"mode: free\n", "", "mode: missing"},
      {"T_s: 20", "T_s: 0", "T_s: must be > 0"},
      {"T_s: 20", "T_s: -1", "T_s: must be > 0"},
      {"T_s: 20", "T_s: twenty", "T_s: expected a number"},
      {"q0_deg: [5, -10, 10, 20, -10, -20]", "q0_deg: [5, -10, 10, 20, -10, 175]", "q0_deg: joint 6: 175 deg outside the limits [-170, 170] deg"},
      {"q0_deg: [5, -10, 10, 20, -10, -20]", "q0_deg: [5, -10, 10]", "q0_deg: expected a list of 6 numbers"},
      {"  particles: 6", "  particles: six", "search.particles: expected an integer"},
      {"  particles: 6", "  particle: 6", "search.particle: unknown key"},
      {"name: small", "name: small\ncolour: blue", "colour: unknown key"},
      {"  qdot_max_deg_s: 10", "  qdot_max_deg_s: -10", "limits.qdot_max_deg_s: must be > 0"},
      {"mode: free", "mode: floating", "mode: 'floating' is not one of"},
      // An algorithm's own setting (the registry's) given to another algorithm.
      {"  particles: 6\n", "  algorithm: pagmo-de\n  particles: 8\n  w0: 0.8\n", "search.w0: applies to algorithm hpso only"},
      {"  particles: 6\n", "  algorithm: pagmo-de\n  particles: 6\n", "search.particles: pagmo needs a population in 7..100000"},
  };
  for (const auto& b : cases) {
    std::string body = kSmallCase;
    const auto pos = body.find(b.edit_from);
    ASSERT_NE(pos, std::string::npos) << b.edit_from;
    body.replace(pos, b.edit_from.size(), b.edit_to);
    const std::string c = writeCase(body);
    const fs::path out = dir_ / "out";
    const auto r = test::runAerom("plan " + c + " --out " + out.string() + " --quiet");
    EXPECT_NE(r.exit_code, 0) << b.field;
    EXPECT_NE(r.output.find(c), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(b.field), std::string::npos) << "want '" << b.field << "' in: " << r.output;
    EXPECT_FALSE(fs::exists(out)) << "a failed plan must leave nothing: " << b.field;
  }
}

TEST_F(PlanCli, CostCommandPrintsEveryTerm) {
  const std::string c = writeCase(kSmallCase);
  const auto r = test::runAerom("cost --trajectory " + test::sourcePath("examples/trajectories/case2_quintic.json") +
                                " --case " + c);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* term : {"Gamma_1", "Gamma_2", "Gamma ", "dq (deg)", "dchi_b", "limits", "fitness"})
    EXPECT_NE(r.output.find(term), std::string::npos) << term;
  // The limits at the exact extrema, as `plan` reports them (the quintic is far inside them).
  EXPECT_NE(r.output.find("limits      respected at the exact extrema (exceedance 0)"), std::string::npos) << r.output;
}

TEST(Refine, PaperFormulationLandsExactlyOnTheEndPoint) {
  const RobotModel m = test::paperRobot();
  Eigen::VectorXd q0(6), qf(6);
  q0 << 0, 30, 30, 20, 50, 30;
  qf << 10, 0, 60, 10, 30, 20;
  PlanningProblem p(m, BezierFormulation::paper(q0 * kRadPerDeg, qf * kRadPerDeg), 20.0);
  p.mode = BaseMode::Fixed;
  p.gamma1_weight = 0;
  Eigen::VectorXd start = qf * kRadPerDeg;
  start[0] += 0.3 * kRadPerDeg;
  start[4] -= 0.2 * kRadPerDeg;
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {start}, RefineOptions{});
  EXPECT_EQ(r.best.x, qf * kRadPerDeg);
  EXPECT_EQ(r.best.constraint_norm, 0.0);
}

// Case 2 motion in the general formulation (degree 7: 12 variables), small discretization.
PlanningProblem case2General(const RobotModel& m, int degree = 7) {
  Eigen::VectorXd q0(6), qf(6);
  q0 << 5, -10, 10, 20, -10, -20;
  qf << -10, -20, 0, 0, 0, -40;
  PlanningProblem p(m, BezierFormulation::general(q0 * kRadPerDeg, qf * kRadPerDeg, degree), 20.0);
  p.gamma2_weight = 0;
  p.integrator.kind = IntegratorKind::Magnus6;
  p.integrator.steps = 10;
  p.quadrature.panels = 5;
  p.limits.qdot_max = Eigen::VectorXd::Constant(6, 10 * kRadPerDeg);
  p.limits.qddot_max = Eigen::VectorXd::Constant(6, 5 * kRadPerDeg);
  return p;
}

// Case 3 motion (re-orientation from rpy (-5, 5, -5) deg to zero), general formulation.
PlanningProblem case3General(const RobotModel& m, double qdot_deg_s, double qddot_deg_s2) {
  Eigen::VectorXd q0(6), qf(6);
  q0 << -10, 30, 40, 60, 30, 75;
  qf << 10, 20, 50, 75, 45, 90;
  PlanningProblem p(m, BezierFormulation::general(q0 * kRadPerDeg, qf * kRadPerDeg, 7), 20.0);
  p.integrator.kind = IntegratorKind::Magnus6;
  p.integrator.steps = 10;
  p.quadrature.panels = 5;
  p.base_initial.attitude = Eigen::Quaterniond(rotationFromRpy<double>(Vec3<double>(-5 * kRadPerDeg, 5 * kRadPerDeg, -5 * kRadPerDeg)));
  p.base_desired = BasePose<double>();
  p.base_reference = *p.base_desired;
  p.limits.qdot_max = Eigen::VectorXd::Constant(6, qdot_deg_s * kRadPerDeg);
  p.limits.qddot_max = Eigen::VectorXd::Constant(6, qddot_deg_s2 * kRadPerDeg);
  return p;
}

RefineOptions fewStarts() {
  RefineOptions o;
  o.late_starts = 1;
  o.random_starts = 1;
  o.threads = 1;
  return o;
}

TEST(Refine, GeneralFormulationLowersGamma1WithinTheExactLimits) {
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case2General(m);
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  RefineOptions o = fewStarts();
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {line}, o);
  const double before = evaluateCostTerms(p, line.data()).gamma1;
  const CostTerms<double> after = evaluateCostTerms(p, r.best.x.data());
  EXPECT_TRUE(r.best.refined);
  EXPECT_LT(after.gamma1, 0.8 * before);  // the straight line gives ~76 here; SLSQP reaches < 40
  EXPECT_EQ(after.dq, Eigen::VectorXd::Zero(6));
  // The best presses on a limit to within the tightening (1e-7 of the limit) and SLSQP's
  // tolerance: the constraints are the exact window maxima, with no margin.
  {
    const BezierTrajectory<double> traj(p.formulation.controlPoints(r.best.x.data()), p.T);
    double closest = HUGE_VAL;
    for (const auto& j : exactLimitMargins(traj, p.limits).joints)
      closest = std::min({closest, j.margin_qdot / p.limits.qdot_max[j.joint], j.margin_qddot / p.limits.qddot_max[j.joint]});
    EXPECT_GE(closest, 0.0);
    EXPECT_LT(closest, 1e-6) << r.best.label << ": " << r.best.status;
  }
  // Every refined candidate holds the true limits at its exact extrema.
  for (const auto& c : r.all) {
    if (!c.refined) continue;
    const BezierTrajectory<double> traj(p.formulation.controlPoints(c.x.data()), p.T);
    const LimitMargins lm = exactLimitMargins(traj, p.limits);
    EXPECT_TRUE(lm.respected()) << c.label << ": exceeded by " << lm.violation;
    EXPECT_EQ(c.limit_violation, 0.0) << c.label;
    // The log holds one record per evaluation, numbered 1..N, and the returned point is one of
    // the evaluated ones (NLopt returns the best it saw): its objective is in the log.
    ASSERT_EQ(static_cast<int>(c.history.size()), c.evaluations) << c.label;
    double closest = HUGE_VAL;
    for (size_t k = 0; k < c.history.size(); ++k) {
      EXPECT_EQ(c.history[k].evaluation, static_cast<int>(k) + 1);
      closest = std::min(closest, std::abs(c.history[k].objective - c.objective));
    }
    EXPECT_LE(closest, 1e-12 * c.objective) << c.label;
  }
}

TEST(Refine, HullViolatedButExactExtremaInsideIsAccepted) {
  // Take the refined case-2 path, whose velocity limit is active: the control points of qdot lie
  // outside the limit (the hull is conservative) while the curve does not.
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m);
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, fewStarts());
  const Eigen::VectorXd x = r.best.x;
  const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
  // Set each limit halfway between the exact peak and the hull peak, where they differ.
  bool any = false;
  for (int i = 0; i < 6; ++i) {
    const auto e = traj.exactBounds(i), h = traj.hullBounds(i);
    ASSERT_LE(e.qdot.absMax(), h.qdot.absMax() * (1 + 1e-15));
    if (h.qdot.absMax() > e.qdot.absMax() * (1 + 1e-6)) {
      p.limits.qdot_max[i] = 0.5 * (e.qdot.absMax() + h.qdot.absMax());
      any = true;
    }
  }
  ASSERT_TRUE(any) << "no joint whose hull differs from its exact peak";
  const CostTerms<double> t = evaluateCostTerms(p, x.data());
  EXPECT_GT(t.limit_violation[1], 0.0);                  // the hull says "violated"
  EXPECT_EQ(exactLimitViolation(traj, p.limits), 0.0);   // the exact extrema say "inside"
  EXPECT_EQ(evaluateFitness(p, FitnessSettings{}, x.data()).violation, 0.0);  // the search accepts it
  RefineOptions none;
  none.straight_line = false;
  none.late_starts = none.random_starts = 0;
  none.candidates = 1;
  const RefineResult again = refineCandidates(p, FitnessSettings{}, {x}, none);
  for (const auto& c : again.all)
    if (!c.refined) {
      EXPECT_TRUE(c.feasible) << "the unrefined start must count as within the limits";
    }
  EXPECT_TRUE(again.best.feasible);
}

// The limit rows of the refine (refine/src/limit_windows.hpp): each row is the exact maximum of
// s q_i^(d) over its window of u minus the bound, and its gradient row is the derivative of that
// maximum (Danskin), checked here against dense samples of the curve and central differences.
// Central differences (h = 1e-6 rad) of every row of `rows` at x against its Jacobian J
// (rows x decision size, row-major), within tolerance(row, entry).
void expectRowGradients(const detail::WindowRows& rows, const Eigen::VectorXd& x, const std::vector<double>& J,
                        const std::function<double(int, double)>& tolerance) {
  const double h = 1e-6;
  const int m = rows.size(), nx = static_cast<int>(x.size());
  std::vector<double> gp(m), gm(m);
  for (int d = 0; d < nx; ++d) {
    Eigen::VectorXd xp = x, xm = x;
    xp[d] += h;
    xm[d] -= h;
    rows.evaluate(xp.data(), gp.data(), nullptr, 0);
    rows.evaluate(xm.data(), gm.data(), nullptr, 0);
    for (int k = 0; k < m; ++k) {
      const double jac = J[static_cast<size_t>(k) * nx + d];
      EXPECT_NEAR((gp[k] - gm[k]) / (2 * h), jac, tolerance(k, jac)) << "row " << k << " column " << d;
    }
  }
}

TEST(Refine, LimitWindowRowsAreTheWindowMaximaWithTheirGradients) {
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case2General(m);
  Eigen::VectorXd x = p.formulation.straightLineDecision();
  for (int d = 0; d < x.size(); ++d) x[d] += 0.2 * std::sin(1.3 * d + 0.4);
  detail::LimitWindows lw(p, x, 4, 0.0);  // no tightening: g = max - limit
  for (int i = 0; i < m.nq(); ++i)
    if (!lw.has(i, detail::LimitKind::Q)) lw.add(i, detail::LimitKind::Q);
  const int rows = lw.size(), nx = p.decisionSize();
  ASSERT_EQ(rows, 2 * 4 * 3 * m.nq());
  std::vector<double> g(rows), J(static_cast<size_t>(rows) * nx);
  lw.evaluate(x.data(), g.data(), J.data(), nx);

  // Values: the max over 4001 samples of each window is below the row's maximum by at most the
  // sampling error (the curve's second u-derivative times the half spacing squared; bounded here
  // by 1e-6 of the largest value), and never above it by more than rounding.
  const BezierTrajectory<double> c(p.formulation.controlPoints(x.data()), p.T);
  const int n = m.nq();
  int r = 0;
  for (const detail::LimitCurve& curve : lw.curves()) {
    const int i = curve.joint, order = static_cast<int>(curve.kind);
    const double hi = order == 0 ? p.limits.q_max[i] : order == 1 ? p.limits.qdot_max[i] : p.limits.qddot_max[i];
    const double lo = order == 0 ? p.limits.q_min[i] : -hi;
    for (int w = 0; w < lw.windows(); ++w) {
      double top = -HUGE_VAL, bottom = HUGE_VAL, scale = 0;
      for (int k = 0; k <= 4000; ++k) {
        const double u = (w + k / 4000.0) / lw.windows();
        Eigen::VectorXd q(n), qd(n), qdd(n);
        c.evaluate(u * p.T, &q, &qd, &qdd);
        const double v = order == 0 ? q[i] : order == 1 ? qd[i] : qdd[i];
        top = std::max(top, v);
        bottom = std::min(bottom, v);
        scale = std::max(scale, std::abs(v));
      }
      const double slack = 1e-6 * scale, rounding = 1e-12 * (1 + scale);
      EXPECT_LE(top - hi, g[r] + rounding) << "row " << r;
      EXPECT_GE(top - hi, g[r] - slack) << "row " << r;
      EXPECT_LE(lo - bottom, g[r + 1] + rounding) << "row " << r + 1;
      EXPECT_GE(lo - bottom, g[r + 1] - slack) << "row " << r + 1;
      r += 2;
    }
  }
  ASSERT_EQ(r, rows);

  // Gradients: central differences of the rows (h = 1e-6 rad). Each row is the max of functions
  // linear in x, smooth where its maximizer is unique: truncation O(h^2) times the max's
  // curvature, rounding about eps |g| / h ~ 1e-10.
  expectRowGradients(lw, x, J, [&](int, double jac) { return 1e-6 * (1 + std::abs(jac)); });
}

// Where q0 (or q^f) sits on a position limit, three pinned control points put the curve on the
// bound with a triple root, and the end window's row is the divided one (limit_windows.hpp): max of
// h = s (q - v) / u^3 over the window, times its width cubed. It is <= 0 exactly when the sampled
// curve keeps to the bound there, and its gradient agrees with central differences; at the
// pinned end it does not vanish (the undivided maximum's did, and SLSQP ran to its cap).
TEST(Refine, DividedRowsAtALimitPinnedEndKeepTheCurveToTheBound) {
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m, 9);
  // Joint 1's upper limit at q0 and joint 2's lower limit at q^f.
  p.limits.q_max[0] = p.formulation.q0()[0];
  p.limits.q_min[1] = p.formulation.qf()[1];
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  int beyond = 0, within = 0;  // divided rows whose curve leaves the bound, and keeps to it
  for (double amplitude : {0.05, -0.05, 0.2}) {
    Eigen::VectorXd x = line;
    for (int d = 0; d < x.size(); ++d) x[d] += amplitude * std::sin(1.3 * d + 0.4);
    detail::LimitWindows lw(p, x, 4, 1e-7);
    if (!lw.has(0, detail::LimitKind::Q)) lw.add(0, detail::LimitKind::Q);
    if (!lw.has(1, detail::LimitKind::Q)) lw.add(1, detail::LimitKind::Q);
    const int rows = lw.size(), nx = p.decisionSize();
    std::vector<double> g(rows), J(static_cast<size_t>(rows) * nx);
    lw.evaluate(x.data(), g.data(), J.data(), nx);
    const BezierTrajectory<double> c(p.formulation.controlPoints(x.data()), p.T);
    int r = 0, divided = 0;
    for (const detail::LimitCurve& curve : lw.curves()) {
      for (int w = 0; w < lw.windows(); ++w, r += 2) {
        if (curve.kind != detail::LimitKind::Q) continue;
        const bool q0_row = curve.joint == 0 && w == 0, qf_row = curve.joint == 1 && w == lw.windows() - 1;
        if (!q0_row && !qf_row) continue;
        ++divided;
        // The side on the limit: the upper one at q0 for joint 1, the lower one at q^f for joint 2.
        const int row = q0_row ? r : r + 1;
        double worst = -HUGE_VAL;
        for (int k = 1; k <= 4000; ++k) {
          const double u = (w + (q0_row ? k : k - 1) / 4000.0) / lw.windows();
          Eigen::VectorXd q(m.nq());
          c.evaluate(u * p.T, &q);
          worst = std::max(worst, q0_row ? q[0] - p.limits.q_max[0] : p.limits.q_min[1] - q[1]);
        }
        EXPECT_EQ(worst > 1e-12, g[row] > 0) << "amplitude " << amplitude << " row " << row << ": curve " << worst
                                              << " beyond, row " << g[row];
        ++(worst > 1e-12 ? beyond : within);
        double slope = 0;
        for (int d = 0; d < nx; ++d) slope += std::abs(J[static_cast<size_t>(row) * nx + d]);
        EXPECT_GT(slope, 0.0) << "row " << row;
      }
    }
    EXPECT_EQ(divided, 2);
    expectRowGradients(lw, x, J, [&](int, double jac) { return 1e-6 * (1 + std::abs(jac)); });
  }
  EXPECT_GT(beyond, 0);  // both cases were met
  EXPECT_GT(within, 0);
}

TEST(Refine, GradientsAreExactTangentJetsAndDifferencesAgree) {
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case3General(m, 30, 20);
  RefineOptions o;
  o.constrain_base_attitude = true;
  o.objective = RefineOptions::Objective::PeakAttitude;
  Eigen::VectorXd x = p.formulation.straightLineDecision();
  for (int d = 0; d < x.size(); ++d) x[d] += 0.05 * std::sin(1.7 * d + 0.3);
  const RefineFunctions tan = evaluateRefineFunctions(p, o, x, RefineDerivatives::Tangent);
  const RefineFunctions jet = evaluateRefineFunctions(p, o, x, RefineDerivatives::Jets);
  ASSERT_EQ(tan.values.size(), 1 + 3 + 15);
  const double scale = jet.jacobian.cwiseAbs().maxCoeff();
  // Both are exact derivatives of the same discrete map: they agree to rounding.
  EXPECT_LT((tan.values - jet.values).cwiseAbs().maxCoeff(), 1e-12 * (1 + jet.values.cwiseAbs().maxCoeff()));
  EXPECT_LT((tan.jacobian - jet.jacobian).cwiseAbs().maxCoeff(), 1e-12 * scale);
  // Central differences (here only, as an independent check): truncation O(h^2) ~ 1e-12 relative,
  // rounding ~ eps |f| / h ~ 1e-10 for h = 1e-6 rad.
  const double h = 1e-6;
  for (int d = 0; d < x.size(); ++d) {
    Eigen::VectorXd xp = x, xm = x;
    xp[d] += h;
    xm[d] -= h;
    const Eigen::VectorXd fd = (evaluateRefineFunctions(p, o, xp).values - evaluateRefineFunctions(p, o, xm).values) / (2 * h);
    for (int r = 0; r < fd.size(); ++r)
      EXPECT_NEAR(fd[r], tan.jacobian(r, d), 1e-6 * (1 + std::abs(tan.jacobian(r, d))) + 1e-7 * scale)
          << "row " << r << " column " << d;
  }
}

TEST(Refine, EndEffectorGradientsInTangentFormMatchJets) {
  // The end-effector pose rows at T (free end, general formulation): tangent propagation and Jets
  // are exact derivatives of the same discrete map.
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m);
  p.formulation = BezierFormulation::general(p.formulation.q0(), p.formulation.qf(), 7, true);
  Placement<double> target;
  target.R = rotationFromRpy<double>(Vec3<double>(165 * kRadPerDeg, -15 * kRadPerDeg, 50 * kRadPerDeg));
  target.t = Vec3<double>(1.05, 0.2, -0.9);
  p.ee_desired = target;
  RefineOptions o;
  o.constrain_end_effector_position = true;
  o.constrain_end_effector_attitude = true;
  Eigen::VectorXd x = p.formulation.straightLineDecision();
  for (int d = 0; d < x.size(); ++d) x[d] += 0.05 * std::sin(1.3 * d + 0.1);
  const RefineFunctions tan = evaluateRefineFunctions(p, o, x, RefineDerivatives::Tangent);
  const RefineFunctions jet = evaluateRefineFunctions(p, o, x, RefineDerivatives::Jets);
  ASSERT_EQ(tan.values.size(), 1 + 6);
  ASSERT_EQ(tan.jacobian.cols(), 6 * 3);
  EXPECT_LT((tan.values - jet.values).cwiseAbs().maxCoeff(), 1e-12 * (1 + jet.values.cwiseAbs().maxCoeff()));
  EXPECT_LT((tan.jacobian - jet.jacobian).cwiseAbs().maxCoeff(), 1e-12 * jet.jacobian.cwiseAbs().maxCoeff());
  // The rows move with q(T) (the last decision of each joint), not only with the base.
  EXPECT_GT(tan.jacobian.block(1, 2, 6, 1).norm(), 0.1);
}

TEST(Refine, ReorientationIsReachedToTheTolerance) {
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case3General(m, 30, 20);
  RefineOptions o = fewStarts();
  o.constrain_base_attitude = true;
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
  ASSERT_TRUE(r.reached) << r.best.label << " " << r.best.status << " |h| = " << r.best.constraint_norm;
  EXPECT_LE(r.best.constraint_norm, o.constraint_tolerance);
  EXPECT_EQ(r.best.limit_violation, 0.0);
  // In the discretization of the final solve (the accuracy check may have refined it) ...
  ASSERT_TRUE(r.accuracy.checked);
  PlanningProblem last = p;
  last.integrator.steps = r.accuracy.steps;
  last.quadrature.panels = r.accuracy.panels;
  EXPECT_LE(evaluateCostTerms(last, r.best.x.data()).base_error.tail<3>().norm(), o.constraint_tolerance);
  // ... and by the reference integration (CVODE, rtol 1e-12), measured here independently.
  PlanningProblem reference = p;
  reference.integrator = referenceIntegratorSettings();
  const CostTerms<double> t = evaluateCostTerms(reference, r.best.x.data());
  EXPECT_LE(t.base_error.tail<3>().norm(), o.accuracy_tolerance) << "after " << r.accuracy.rounds << " rounds";
  EXPECT_TRUE(r.accuracy.passed);
  EXPECT_LE(std::abs(r.accuracy.objective_discrete - t.objective()), o.accuracy_gamma_rtol * t.objective());
}

// The paper robot on a 3 kg base (its inertia scaled with the mass): it turns more, so that 4
// Magnus6 steps leave the re-orientation and Gamma visibly off the reference.
RobotModel lightBaseRobot() {
  RobotModel m = test::paperRobot();
  m.base.mass = 3.0;
  m.base.inertia *= 3.0 / 80.0;
  return m;
}
PlanningProblem coarseLightBaseReorientation(const RobotModel& light) {
  PlanningProblem p = case3General(light, 30, 20);
  p.integrator.steps = 4;
  p.quadrature.panels = 4;
  return p;
}
// Its plan from the straight line with the accuracy check off: the coarse discretization's optimum.
RefineResult uncheckedFromTheStraightLine(const PlanningProblem& p, RefineOptions o) {
  o.accuracy_check = false;
  return refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
}

TEST(Refine, AccuracyCheckRaisesTheDiscretizationUntilTheReferenceAgrees) {
  // A light (3 kg) base turns more, so 4 Magnus6 steps leave the re-orientation and Gamma visibly
  // off the reference: the check must refine the discretization and continue, and say so.
  const RobotModel m = lightBaseRobot();
  const PlanningProblem p = coarseLightBaseReorientation(m);
  RefineOptions o = fewStarts();
  o.constrain_base_attitude = true;
  const RefineResult coarse = uncheckedFromTheStraightLine(p, o);
  PlanningProblem reference = p;
  reference.integrator = referenceIntegratorSettings();
  const CostTerms<double> before = evaluateCostTerms(reference, coarse.best.x.data());
  ASSERT_GT(before.base_error.tail<3>().norm(), o.accuracy_tolerance) << "the coarse plan is already accurate";
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
  EXPECT_GT(r.accuracy.rounds, 0);
  EXPECT_GT(r.accuracy.steps, p.integrator.steps);
  // Each candidate says the discretization its objective is measured in: the winner's is the
  // continuation's, the others' the refine's own (so the list compares only at equal steps).
  EXPECT_EQ(r.best.steps, r.accuracy.steps);
  EXPECT_EQ(r.best.panels, r.accuracy.panels);
  EXPECT_NEAR(r.best.objective, r.accuracy.objective_discrete, 1e-12 * r.best.objective);
  int others = 0;
  for (const RefinedCandidate& c : r.all) {
    if (c.label == r.best.label) continue;
    EXPECT_EQ(c.steps, p.integrator.steps) << c.label;
    ++others;
  }
  EXPECT_GE(others, 2);  // the late and random starts and the unrefined search point, less the winner
  const CostTerms<double> after = evaluateCostTerms(reference, r.best.x.data());
  EXPECT_TRUE(r.reached) << r.verdict;
  EXPECT_LE(after.base_error.tail<3>().norm(), o.accuracy_tolerance);
  EXPECT_NEAR(r.accuracy.objective_reference, after.objective(), 1e-9 * after.objective());
}

TEST(Refine, ClosedAttitudeLoopIsReachedWithinTheExactLimits) {
  // Case 2 with the final base attitude equal to the initial one (case2-zero, smaller): the
  // optimum presses on the acceleration limits, met by the window maxima to SLSQP's tolerance
  // inside the tightening, which must not be taken for a violation.
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m, 10);
  p.base_desired = p.base_initial;
  p.base_reference = p.base_initial;
  RefineOptions o = fewStarts();
  o.random_starts = 0;
  o.late_starts = 0;
  o.constrain_base_attitude = true;
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
  ASSERT_TRUE(r.reached) << r.best.label << " " << r.best.status << " |h| = " << r.best.constraint_norm
                         << ", limits exceeded by " << r.best.limit_violation;
  EXPECT_LE(r.best.constraint_norm, o.constraint_tolerance);
  const BezierTrajectory<double> traj(p.formulation.controlPoints(r.best.x.data()), p.T);
  const LimitMargins lm = exactLimitMargins(traj, p.limits);
  EXPECT_TRUE(lm.respected());
  double closest = HUGE_VAL;  // an acceleration limit is active: met to within 1e-6 of it
  for (const auto& j : lm.joints) closest = std::min(closest, j.margin_qddot / p.limits.qddot_max[j.joint]);
  EXPECT_LT(closest, 1e-6);
}

TEST(Refine, UnreachableTargetIsReportedWithTheClosestApproach) {
  // Re-orienting by ~8.7 deg with 2 deg/s and 1 deg/s^2 is out of reach: the plan says so, stays
  // within the limits, and carries the smallest attitude error it found.
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case3General(m, 2, 1);
  RefineOptions o = fewStarts();
  o.constrain_base_attitude = true;
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
  EXPECT_FALSE(r.reached);
  EXPECT_FALSE(r.best.feasible);
  std::string all;
  for (const auto& c : r.all)
    all += c.label + ": " + c.status + ", |h| " + std::to_string(c.constraint_norm) + ", limits " +
           std::to_string(c.limit_violation) + "\n";
  EXPECT_TRUE(r.best.closest_approach) << all;
  EXPECT_EQ(r.best.limit_violation, 0.0);
  EXPECT_GT(r.best.constraint_norm, 1e-3);  // rad: far from the tolerance
  // The closest approach is no worse than the straight line's error.
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  EXPECT_LE(r.best.constraint_norm, refineConstraints(p, o, line).norm());
}

// Gauss-Legendre nodes and weights on [0, 1] (Golub-Welsch), exact for polynomials of degree
// < 2 count: an integration of the acceleration norm independent of SmoothVariables' closed form.
void gaussLegendre01(int count, std::vector<double>& u, std::vector<double>& w) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(count, count);
  for (int k = 1; k < count; ++k) J(k - 1, k) = J(k, k - 1) = k / std::sqrt(4.0 * k * k - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(J);
  u.resize(count);
  w.resize(count);
  for (int k = 0; k < count; ++k) {
    u[k] = 0.5 * (es.eigenvalues()[k] + 1);
    w[k] = es.eigenvectors()(0, k) * es.eigenvectors()(0, k);  // 2 v0^2 on [-1, 1], halved
  }
}

TEST(Refine, SmoothVariablesAreOrthonormalInTheAccelerationNorm) {
  // x = T z with T^T G T = c^2 I, G the acceleration norm of a joint's decision slots
  // (int_0^1 (d^2 dq / du^2)^2 du = x^T G x) and det T = 1; checked against a Gauss-Legendre
  // integration of the formulation's own second-derivative weights, on every degree from the
  // least to the most and with a given and a free end.
  std::vector<double> nodes, weights;
  gaussLegendre01(30, nodes, weights);  // exact to degree 59 >= 2 (24 - 2)
  const Eigen::VectorXd q0 = Eigen::Vector2d(0.1, -0.3), qf = Eigen::Vector2d(0.7, 0.2);
  std::mt19937 rng(3);
  for (int m = 6; m <= kMaxBezierDegree; ++m)
    for (const bool free_end : {false, true}) {
      const BezierFormulation f = BezierFormulation::general(q0, qf, m, free_end);
      const detail::SmoothVariables sv(f);
      const int per = f.pointsPerJoint(), nx = f.decisionSize();
      const std::string at = "degree " + std::to_string(m) + (free_end ? ", free end" : "");
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(per, per);
      std::vector<double> b(per);
      for (size_t k = 0; k < nodes.size(); ++k) {
        f.basisWeights(1.0, 2, nodes[k], b.data());
        const Eigen::Map<const Eigen::VectorXd> v(b.data(), per);
        G += weights[k] * v * v.transpose();
      }
      // Sums of O(m) products of weights up to max|G|: rounding, 1e-13 of the largest entry.
      EXPECT_LE((sv.gram() - G).cwiseAbs().maxCoeff(), 1e-13 * G.cwiseAbs().maxCoeff()) << at;
      const Eigen::MatrixXd& T = sv.basis();
      const double c2 = sv.scale() * sv.scale();
      // T^T G T = c^2 I to the rounding of T = c L^-T, which grows with cond(G).
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(G);
      const double cond = svd.singularValues()(0) / svd.singularValues()(per - 1);
      EXPECT_LE((T.transpose() * sv.gram() * T / c2 - Eigen::MatrixXd::Identity(per, per)).cwiseAbs().maxCoeff(),
                64 * std::numeric_limits<double>::epsilon() * cond)
          << at << ", cond(G) " << cond;
      EXPECT_NEAR(T.determinant(), 1.0, 1e-12 * std::sqrt(cond)) << at;
      // The maps invert each other, and rowsToZ is the derivative of x -> a . x through toX: its
      // entry i is a . toX(e_i) (a linear map, so exactly its image of the unit vector).
      const Eigen::VectorXd z = test::randomVector(rng, nx, -1, 1), a = test::randomVector(rng, nx, -1, 1);
      const Eigen::VectorXd back = sv.toZ(sv.toX(z.data()).data());
      EXPECT_LE((back - z).cwiseAbs().maxCoeff(), 64 * std::numeric_limits<double>::epsilon() * std::sqrt(cond)) << at;
      Eigen::VectorXd row = a;
      sv.rowsToZ(row.data(), 1, nx);
      for (int i = 0; i < nx; ++i) {
        const Eigen::VectorXd unit = Eigen::VectorXd::Unit(nx, i);
        EXPECT_NEAR(row[i], a.dot(sv.toX(unit.data())), 1e-14 * a.cwiseAbs().sum() * T.cwiseAbs().maxCoeff()) << at;
      }
    }
  const BezierFormulation paper = BezierFormulation::paper(q0, qf);
  EXPECT_THROW(detail::SmoothVariables{paper}, std::invalid_argument);
}

TEST(Refine, SmoothVariablesAreRefusedWithThePaperFormulation) {
  const RobotModel m = test::paperRobot();
  const PlanningProblem p(m, BezierFormulation::paper(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Constant(6, 0.2)), 20.0);
  RefineOptions o = fewStarts();
  o.variables = RefineOptions::Variables::Smooth;
  try {
    refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("refine.variables: smooth needs the general formulation"), std::string::npos) << e.what();
  }
}

TEST(Refine, SmoothVariablesEndAtTheSameMinimumAsTheControlPoints) {
  // The same NLP in other variables: from the straight line, a solve within the limits (case 2's
  // motion) and one with the base attitude as equalities (case 3's re-orientation) end at the same
  // minimum either way, on their tolerances (ftol_rel 1e-12), and within the exact limits.
  const RobotModel m = test::paperRobot();
  for (const bool reorient : {false, true}) {
    const PlanningProblem p = reorient ? case3General(m, 30, 20) : case2General(m);
    RefineOptions o = fewStarts();
    o.late_starts = o.random_starts = 0;
    o.straight_line = false;
    o.constrain_base_attitude = reorient;
    o.accuracy_check = false;
    const std::vector<Eigen::VectorXd> starts = {p.formulation.straightLineDecision()};
    const RefineResult cp = refineCandidates(p, FitnessSettings{}, starts, o);
    o.variables = RefineOptions::Variables::Smooth;
    const RefineResult smooth = refineCandidates(p, FitnessSettings{}, starts, o);
    for (const RefineResult* r : {&cp, &smooth}) {
      EXPECT_TRUE(r->best.refined && r->best.feasible) << reorient << " " << r->best.status;
      EXPECT_EQ(r->best.limit_violation, 0.0) << reorient;
      EXPECT_EQ(r->best.status.find("MAXEVAL"), std::string::npos) << r->best.status;
    }
    // Each ends on SLSQP's tolerances (xtol_rel 1e-10, ftol_rel 1e-12): 6e-12 and 2e-13 apart
    // relative, measured; xtol_rel is the bound asserted.
    EXPECT_NEAR(smooth.best.objective, cp.best.objective, o.xtol_rel * cp.best.objective) << "reorient " << reorient;
    EXPECT_NE(smooth.best.evaluations, cp.best.evaluations);  // another path to it
  }
}

TEST(Refine, OneAndTwoThreadsGiveTheSameBits) {
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case2General(m);
  RefineOptions o = fewStarts();
  const std::vector<Eigen::VectorXd> starts = {p.formulation.straightLineDecision()};
  const RefineResult a = refineCandidates(p, FitnessSettings{}, starts, o);
  o.threads = 2;
  const RefineResult b = refineCandidates(p, FitnessSettings{}, starts, o);
  ASSERT_EQ(a.all.size(), b.all.size());
  for (size_t k = 0; k < a.all.size(); ++k) {
    EXPECT_EQ(a.all[k].label, b.all[k].label);
    EXPECT_EQ(a.all[k].x, b.all[k].x) << a.all[k].label;
    EXPECT_EQ(a.all[k].objective, b.all[k].objective);
  }
  EXPECT_EQ(a.best.x, b.best.x);
}

TEST(Refine, AnErrorInOneStartReachesTheCallerOnAnyThreadCount) {
  // An exception inside a start's solve (here from the progress callback, inside NLopt's
  // callbacks) stops that start, cancels any continuation under way, and is rethrown by
  // refineCandidates once the threads are done: never lost, never escaping a worker thread.
  const RobotModel m = test::paperRobot();
  const PlanningProblem p = case2General(m);
  RefineOptions o = fewStarts();
  o.progress = [](const RefineProgress& r) {
    if (r.candidate == 1 && r.evaluation == 7) throw std::runtime_error("start 2 stops at evaluation 7");
  };
  for (const int threads : {1, 2, 3}) {
    o.threads = threads;
    try {
      refineCandidates(p, FitnessSettings{}, {p.formulation.straightLineDecision()}, o);
      ADD_FAILURE() << threads << " threads: no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "start 2 stops at evaluation 7") << threads << " threads";
    }
  }
}

TEST(Refine, TheWinnersContinuationIsTheSameOnAnyThreadCount) {
  // The accuracy check continues the winner; with threads to spare, a thread whose start is done
  // continues the best start so far while the others run, and the others' continuations are
  // cancelled once every start is in (refineCandidates). Two starts on 1 and 2 threads, a
  // problem whose check must continue (a 3 kg base at 4 steps): the same bits every time. (The
  // sanitizer job runs this too, where four starts on 3 threads cost a minute.)
  const RobotModel m = lightBaseRobot();
  const PlanningProblem p = coarseLightBaseReorientation(m);
  RefineOptions o = fewStarts();
  o.constrain_base_attitude = true;
  // The first start is an optimum of the coarse discretization (an unchecked refine's): it ends
  // first and wins, so its continuation runs while the others are refined.
  o.late_starts = 0;
  o.random_starts = 0;
  const Eigen::VectorXd coarse_optimum = uncheckedFromTheStraightLine(p, o).best.x;
  o.candidates = 1;
  const std::vector<Eigen::VectorXd> starts = {coarse_optimum};
  const RefineResult a = refineCandidates(p, FitnessSettings{}, starts, o);
  ASSERT_GT(a.accuracy.rounds, 0);
  ASSERT_GE(a.all.size(), 2u);
  for (const int threads : {2}) {
    o.threads = threads;
    const RefineResult b = refineCandidates(p, FitnessSettings{}, starts, o);
    EXPECT_EQ(a.best.label, b.best.label) << threads << " threads";
    EXPECT_EQ(a.best.x, b.best.x) << threads << " threads";
    EXPECT_EQ(a.best.status, b.best.status);
    EXPECT_EQ(a.best.evaluations, b.best.evaluations);
    EXPECT_EQ(a.best.history.size(), b.best.history.size());
    EXPECT_EQ(a.accuracy.rounds, b.accuracy.rounds);
    EXPECT_EQ(a.accuracy.steps, b.accuracy.steps);
    EXPECT_EQ(a.accuracy.objective_discrete, b.accuracy.objective_discrete);
    EXPECT_EQ(a.accuracy.objective_reference, b.accuracy.objective_reference);
    EXPECT_EQ(a.accuracy.constraint_norm_reference, b.accuracy.constraint_norm_reference);
    ASSERT_EQ(a.all.size(), b.all.size());
    for (size_t k = 0; k < a.all.size(); ++k) {
      EXPECT_EQ(a.all[k].x, b.all[k].x) << a.all[k].label << ", " << threads << " threads";
      EXPECT_EQ(a.all[k].status, b.all[k].status) << a.all[k].label;
    }
    EXPECT_EQ(a.verdict, b.verdict);
  }
}

TEST(Refine, TorqueWindowRowsAreTheWindowExtremaWithTheirGradients) {
  // Every row polished (a limit far below the torques), no tightening: g = extremum - limit.
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m);
  p.T = 10.0;
  Eigen::VectorXd x = p.formulation.straightLineDecision();
  for (int d = 0; d < x.size(); ++d) x[d] += 0.2 * std::sin(1.3 * d + 0.4);
  p.limits.torque_max = Eigen::VectorXd::Constant(6, 1e-9);
  p.limits.torque_max[3] = HUGE_VAL;  // joint 4 unlimited: no rows
  const int windows = 4;
  const detail::TorqueWindows tw(p, windows, 0.0);
  const int rows = tw.size(), nx = p.decisionSize();
  ASSERT_EQ(rows, 2 * windows * 5);
  std::vector<double> g(rows), J(static_cast<size_t>(rows) * nx);
  tw.evaluate(x.data(), g.data(), J.data(), nx);
  const BezierTrajectory<double> c(p.formulation.controlPoints(x.data()), p.T);
  // Per window, the sampled extrema of every joint's torque (one inverse dynamics per sample).
  Eigen::MatrixXd top = Eigen::MatrixXd::Constant(windows, 6, -HUGE_VAL), bottom = Eigen::MatrixXd::Constant(windows, 6, HUGE_VAL);
  for (int w = 0; w < windows; ++w)
    for (int k = 0; k <= 2500; ++k) {
      VecX<double> q(6), qd(6), qdd(6);
      c.evaluate(p.T * (w + k / 2500.0) / windows, &q, &qd, &qdd);
      const VecX<double> tau = jointTorques(m, q, qd, qdd).tau;
      top.row(w) = top.row(w).cwiseMax(tau.transpose());
      bottom.row(w) = bottom.row(w).cwiseMin(tau.transpose());
    }
  int r = 0;
  for (int i : {0, 1, 2, 4, 5}) {
    for (int w = 0; w < windows; ++w) {
      const double scale = std::max(std::abs(top(w, i)), std::abs(bottom(w, i))), lim = p.limits.torque_max[i];
      EXPECT_GE(g[r], top(w, i) - lim - 1e-15 * scale) << "row " << r;
      EXPECT_LE(g[r], top(w, i) - lim + 1e-6 * scale) << "row " << r;
      EXPECT_GE(g[r + 1], -bottom(w, i) - lim - 1e-15 * scale) << "row " << r + 1;
      EXPECT_LE(g[r + 1], -bottom(w, i) - lim + 1e-6 * scale) << "row " << r + 1;
      r += 2;
    }
  }
  // Gradients: central differences (h = 1e-6 rad) of the rows, smooth where the maximizer is
  // unique. Truncation is O(h^2) times the curvature; what dominates is the row value's own noise
  // over 2h: Brent places t* to about 1e-8 relative, so the value moves by up to tau'' dt^2 between
  // the two sides, about 1e-8 of the row's gradient norm here; the tolerance is 1e-6 of it.
  // (A row whose extremum sits at t = 0 or T, where q, qdot and qddot are pinned, has none.)
  expectRowGradients(tw, x, J, [&](int k, double) {
    return 1e-6 * Eigen::Map<const Eigen::VectorXd>(J.data() + static_cast<size_t>(k) * nx, nx).norm() + 1e-12;
  });
}

// A ball of 6 cm where case2-general's straight line, perturbed, passes the gripper close by.
Obstacle ballByTheGripper() {
  Obstacle ball{"ball", {}};
  ball.shape.kind = BodyShape::Kind::Sphere;
  ball.shape.body = -1;
  ball.shape.radius = 0.06;
  ball.shape.placement.t = Vec3<double>(0.97, -0.044, -1.06);
  return ball;
}

TEST(Refine, CollisionWindowRowsAreTheWindowMinimaWithTheirGradients) {
  // case2-general's problem, the example robot's shapes and a ball where the perturbed straight
  // line passes the gripper close by; no tightening: g = margin - the window's smallest distance.
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  PlanningProblem p = case2General(robot.model);
  p.T = 10.0;
  Eigen::VectorXd x = p.formulation.straightLineDecision();
  for (int d = 0; d < x.size(); ++d) x[d] += 0.05 * std::sin(1.3 * d + 0.4);
  p.collision = std::make_shared<const CollisionModel>(robot.model, robot.collisions, std::vector<Obstacle>{ballByTheGripper()});
  p.collision_margin = 0.15;  // wide, so that many rows are polished
  const int windows = 4;
  const detail::CollisionWindows cw(p, windows, 0.0);
  const int rows = cw.size(), nx = p.decisionSize();
  std::vector<double> g(rows), J(static_cast<size_t>(rows) * nx);
  cw.evaluate(x.data(), g.data(), J.data(), nx);
  // Per group (the rows' order: groups by their first pair) and window, the smallest distance at
  // 500 samples per window, with the base pose from CVODE at rtol 1e-12.
  const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
  std::vector<double> times;
  for (int k = 0; k <= 500 * windows; ++k) times.push_back(p.T * k / (500.0 * windows));
  const BasePoseSolution sol = integrateBasePose(robot.model, traj, p.mode, p.base_initial, referenceIntegratorSettings(), times);
  std::map<std::pair<int, int>, int> group_of;
  std::vector<int> group(p.collision->pairs().size());
  for (size_t k = 0; k < group.size(); ++k) {
    const CollisionPair& pr = p.collision->pairs()[k];
    const auto key = std::make_pair(pr.body_a, pr.obstacle ? -1 - pr.shape_b : pr.body_b);
    group[k] = group_of.emplace(key, static_cast<int>(group_of.size())).first->second;
  }
  ASSERT_EQ(rows, windows * static_cast<int>(group_of.size()));
  std::vector<double> dense(rows, HUGE_VAL);
  CollisionData data(robot.model, *p.collision);
  VecX<double> q(6);
  for (size_t k = 0; k < times.size(); ++k) {
    traj.evaluate(times[k], &q);
    computeDistances(robot.model, *p.collision, data, q, basePlacement(sol.pose[k]));
    for (int w = 0; w < windows; ++w) {
      if (times[k] < p.T * w / windows || times[k] > p.T * (w + 1) / windows) continue;
      for (size_t j = 0; j < group.size(); ++j)
        dense[group[j] * windows + w] = std::min(dense[group[j] * windows + w], data.pairs[j].distance);
    }
  }
  std::vector<bool> obstacle_group(group_of.size());
  for (const auto& [key, index] : group_of) obstacle_group[index] = key.second < 0;
  int polished = 0, polished_obstacle = 0;
  for (int r = 0; r < rows; ++r) {
    const double row_min = p.collision_margin - g[r];
    if (dense[r] > detail::CollisionWindows::kFarFactor * p.collision_margin) {
      EXPECT_LE(row_min, dense[r] + 1e-9) << "row " << r;  // a far row: a lower bound
      continue;
    }
    ++polished;
    if (obstacle_group[r / windows]) ++polished_obstacle;
    // Brent's minimum is at most the dense samples' (to GJK's 1e-10 m and the Magnus6 base pose's
    // error, about 1e-9 m here), and above it by at most the samples' spacing squared times the
    // curvature (2.5 ms apart: well below 1e-6 m).
    EXPECT_LE(row_min, dense[r] + 1e-8) << "row " << r;
    EXPECT_GE(row_min, dense[r] - 1e-6) << "row " << r;
  }
  EXPECT_GE(polished, 8);
  EXPECT_GE(polished_obstacle, 1);  // the base pose's derivatives are in the check
  // Gradients: central differences (h = 1e-6) of the rows. The row value is a minimum over time
  // and pairs: smooth where the minimizer is unique. Brent places t* to about 1e-8 relative (the
  // value's noise is d'' dt^2, negligible); what dominates is GJK's witness points on boxes and
  // cylinders (test_collision.cpp: up to 1.2e-3 m per rad), times the decision basis (<= 1).
  // A far row's value is a bounding-sphere bound with, by design, no gradient: not compared.
  int checked = 0;
  expectRowGradients(cw, x, J, [&](int k, double) {
    if (p.collision_margin - g[k] > detail::CollisionWindows::kFarFactor * p.collision_margin) return HUGE_VAL;
    ++checked;
    return 2e-3 + 1e-6 * Eigen::Map<const Eigen::VectorXd>(J.data() + static_cast<size_t>(k) * nx, nx).norm();
  });
  EXPECT_GT(checked, 0);
}

// The collision rows of a solve keep each sample's pair lower bounds for the next evaluation
// (DistanceAnchors). After evaluations at other iterates, a row within reach of the
// margin (3 x) is the same as a fresh evaluation's, bit for bit, value and gradient; a far row may
// take another bound, negative and without a gradient as before. (That an anchor's bound is one,
// which this rests on, is Collision.AnchorsBoundTheDistanceFromBelowAlongAMotion's check.)
TEST(Refine, CollisionRowsAfterOtherIteratesAreAFreshEvaluations) {
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  PlanningProblem p = case2General(robot.model);
  p.T = 10.0;
  p.collision = std::make_shared<const CollisionModel>(robot.model, robot.collisions, std::vector<Obstacle>{ballByTheGripper()});
  p.collision_margin = 0.05;
  const int windows = 6, nx = p.decisionSize();
  const detail::CollisionWindows kept(p, windows, 0.0);
  const int rows = kept.size();
  std::vector<double> g(rows), J(static_cast<size_t>(rows) * nx), g_fresh(rows), J_fresh(static_cast<size_t>(rows) * nx);
  // From a motion that keeps the gripper away from the ball to one that passes it close by (the
  // rows' test above), in 25 iterates: pairs come within reach that were beyond it.
  Eigen::VectorXd near = p.formulation.straightLineDecision(), away = near;
  for (int d = 0; d < near.size(); ++d) {
    near[d] += 0.05 * std::sin(1.3 * d + 0.4);
    away[d] += 0.4 * std::sin(0.7 * d + 2.0);
  }
  int within = 0, far = 0;
  for (int step = 0; step <= 24; ++step) {
    const Eigen::VectorXd x = near + (1.0 - step / 24.0) * (away - near);
    kept.evaluate(x.data(), g.data(), J.data(), nx);
    const detail::CollisionWindows fresh(p, windows, 0.0);
    fresh.evaluate(x.data(), g_fresh.data(), J_fresh.data(), nx);
    for (int r = 0; r < rows; ++r) {
      const auto gradient = [&](const std::vector<double>& jac) {
        return Eigen::Map<const Eigen::VectorXd>(jac.data() + static_cast<size_t>(r) * nx, nx);
      };
      if (p.collision_margin - g_fresh[r] <= detail::CollisionWindows::kFarFactor * p.collision_margin) {
        ++within;
        EXPECT_EQ(g[r], g_fresh[r]) << "row " << r << " after " << step << " steps";
        EXPECT_EQ(gradient(J), gradient(J_fresh)) << "row " << r;
      } else {
        ++far;
        EXPECT_LT(g[r], -(detail::CollisionWindows::kFarFactor - 1) * p.collision_margin) << "row " << r;
        EXPECT_TRUE(gradient(J).isZero(0)) << "row " << r;
      }
    }
  }
  EXPECT_GT(within, 6);
  EXPECT_GT(far, 6);
}

// The torque-limit tests' refine (the straight line and the search's start, one thread; the
// accuracy check optional, as it does not touch the limits) and the checks of its result: every
// limit held at 1 ms sampling and by the exact peaks, which are never below a sample, and each
// binding limit (peak within 1e-3) met within 1e-6 relative; returns how many bind.
RefineResult refineTorqueProblem(const PlanningProblem& p, bool accuracy_check = true) {
  RefineOptions o = fewStarts();
  o.late_starts = 0;
  o.random_starts = 0;
  o.accuracy_check = accuracy_check;
  return refineCandidates(p, FitnessSettings{}, {}, o);
}

int expectTorqueLimitsHeld(const PlanningProblem& p, const VecX<double>& x) {
  const RobotModel& m = p.model();
  const Vec3<double> g = p.gravityInBase();
  const BezierTrajectory<double> c(p.formulation.controlPoints(x.data()), p.T);
  std::vector<double> dense_peak(6, 0.0);
  VecX<double> q(6), qd(6), qdd(6);
  for (int k = 0; k <= 20000; ++k) {
    c.evaluate(std::min(k * 1e-3, p.T), &q, &qd, &qdd);
    const VecX<double> tau = jointTorques(m, q, qd, qdd, p.mode, g).tau;
    for (int i = 0; i < 6; ++i) dense_peak[i] = std::max(dense_peak[i], std::abs(tau[i]));
  }
  const std::vector<TorquePeak> peaks = torquePeaks(m, c, p.mode, g);
  int active = 0;
  for (int i = 0; i < 6; ++i) {
    const double lim = p.limits.torque_max[i];
    if (!std::isfinite(lim)) continue;
    EXPECT_LE(dense_peak[i], lim) << "joint " << i + 1;
    EXPECT_LE(peaks[i].peak_abs, lim) << "joint " << i + 1;
    EXPECT_GE(peaks[i].peak_abs, dense_peak[i]) << "joint " << i + 1;
    if (peaks[i].peak_abs > (1 - 1e-3) * lim) {
      ++active;
      EXPECT_GT(peaks[i].peak_abs, (1 - 1e-6) * lim) << "joint " << i + 1;
    }
  }
  return active;
}

TEST(Refine, TorqueLimitsAreHeldAtTheirPeaks) {
  // Case 2's general problem with every torque limit at 70 % of the unconstrained plan's peak:
  // the refined plan holds every limit at 1 ms sampling, and where a limit binds its exact peak
  // is within 1e-6 relative of it; the disturbance it costs is positive.
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m);
  const RefineResult free_run = refineTorqueProblem(p);
  ASSERT_TRUE(free_run.best.feasible);
  const BezierTrajectory<double> c0(p.formulation.controlPoints(free_run.best.x.data()), p.T);
  const std::vector<TorquePeak> peaks0 = torquePeaks(m, c0, p.mode);
  p.limits.torque_max.resize(6);
  for (int i = 0; i < 6; ++i) p.limits.torque_max[i] = 0.7 * peaks0[i].peak_abs;
  const RefineResult r = refineTorqueProblem(p);
  ASSERT_TRUE(r.best.feasible) << r.best.status;
  EXPECT_EQ(r.verdict, "within the limits");
  EXPECT_GT(r.best.gamma, free_run.best.gamma);
  EXPECT_GE(expectTorqueLimitsHeld(p, r.best.x), 1);
}

TEST(Refine, TorqueLimitsOnAFixedBaseHoldTheArmsWeight) {
  // A fixed, turned base in gravity (the motors carry the arm's weight): case 2's general motion,
  // Gamma_2 the objective. Where the unconstrained plan's peak torque lies inside the motion above
  // what the ends need, and the weight is most of it (joints 1 and 4 here), the limit is put 30 %
  // of the way down to the ends' torque: the refined plan holds each at 1 ms sampling of the
  // torques with gravity, a binding one within 1e-6 relative of its limit. With torque rows that
  // leave the weight out (gravity zero in TorqueWindows) the plan stays the unconstrained one.
  // No accuracy check: Gamma_2 on 5 panels would be doubled three times, which costs 30 s under
  // the sanitizers and changes nothing here.
  const RobotModel m = test::paperRobot();
  PlanningProblem p = case2General(m);
  p.mode = BaseMode::Fixed;
  p.gamma1_weight = 0;
  p.gamma2_weight = 1;
  p.base_initial.attitude = Eigen::Quaterniond(rotationFromRpy<double>(Vec3<double>(10, -5, 30) * kRadPerDeg));
  p.base_reference = p.base_initial;
  p.gravity = Vec3<double>(0, 0, -9.80665);
  const Vec3<double> g = p.gravityInBase();
  const RefineResult free_run = refineTorqueProblem(p, false);
  ASSERT_TRUE(free_run.best.feasible);
  const BezierTrajectory<double> c0(p.formulation.controlPoints(free_run.best.x.data()), p.T);
  const std::vector<TorquePeak> peaks0 = torquePeaks(m, c0, p.mode, g);
  VecX<double> q(6), qd(6), qdd(6);
  std::vector<double> at_ends(6, 0.0);
  for (double t : {0.0, p.T}) {
    c0.evaluate(t, &q, &qd, &qdd);
    const VecX<double> tau = jointTorques(m, q, qd, qdd, p.mode, g).tau;
    for (int i = 0; i < 6; ++i) at_ends[i] = std::max(at_ends[i], std::abs(tau[i]));
  }
  p.limits.torque_max = VecX<double>::Constant(6, HUGE_VAL);
  int limited = 0;
  for (int i = 0; i < 6; ++i)
    if (peaks0[i].peak_abs > at_ends[i] * (1 + 1e-3) && at_ends[i] > 0.5 * peaks0[i].peak_abs) {
      p.limits.torque_max[i] = peaks0[i].peak_abs - 0.3 * (peaks0[i].peak_abs - at_ends[i]);
      ++limited;
    }
  ASSERT_GE(limited, 1);
  const RefineResult r = refineTorqueProblem(p, false);
  ASSERT_TRUE(r.best.feasible) << r.best.status;
  EXPECT_GT(r.best.gamma, free_run.best.gamma);
  EXPECT_GE(expectTorqueLimitsHeld(p, r.best.x), 1);
  // A free base refuses the gravity (validate).
  PlanningProblem free_in_gravity = p;
  free_in_gravity.mode = BaseMode::Free;
  EXPECT_THROW(free_in_gravity.validate(), std::invalid_argument);
}

TEST(Refine, CycleWatchSeesTwoIteratesAlternatingAndNothingElse) {
  using detail::CycleWatch;
  // What SLSQP did on a 7-joint case with torque, collision and end-effector rows: two iterates
  // 6e-5 apart in objective (relative), each evaluation back at the one before last to ~1e-10.
  CycleWatch alternating;
  int fired_at = -1;
  for (int k = 0; k < 200 && fired_at < 0; ++k)
    if (alternating.add((k % 2 ? 119.4605561 : 119.4531630) + 1e-8 * std::sin(k))) fired_at = k;
  EXPECT_EQ(fired_at, 2 + CycleWatch::kEvaluations - 1);  // from the third evaluation on, 50 in a row
  // A converging solve: the steps shrink, and f_{k-2} is farther from f_k than f_{k-1} is.
  CycleWatch converging;
  bool fired = false;
  for (int k = 0; k < 2000; ++k) fired = fired || converging.add(14.28 + std::pow(0.9, k));
  EXPECT_FALSE(fired);
  // Converged: every evaluation the same point, no step.
  CycleWatch converged;
  for (int k = 0; k < 2000; ++k) fired = fired || converged.add(14.28);
  EXPECT_FALSE(fired);
  // Damped oscillation about the optimum (a line search overshooting by less each time): f_{k-2}
  // is not within 1e-4 of the step of f_k.
  CycleWatch damped;
  for (int k = 0; k < 2000; ++k) fired = fired || damped.add(14.28 + (k % 2 ? 1 : 2) * std::pow(0.99, k));
  EXPECT_FALSE(fired);
  // One evaluation that breaks the alternation starts the count again; reset() forgets the rest.
  CycleWatch broken;
  for (int k = 0; k < 2 + CycleWatch::kEvaluations - 1; ++k) EXPECT_FALSE(broken.add(k % 2 ? 2.0 : 1.0));
  EXPECT_FALSE(broken.add(1.5));  // the last was 1.0: now 1.0 and 1.5 alternate
  for (int k = 0; k < CycleWatch::kEvaluations - 1; ++k) EXPECT_FALSE(broken.add(k % 2 ? 1.5 : 1.0));
  EXPECT_TRUE(broken.add(1.5));
  broken.reset();
  for (int k = 0; k < 2 + CycleWatch::kEvaluations - 1; ++k) EXPECT_FALSE(broken.add(k % 2 ? 2.0 : 1.0));
  EXPECT_TRUE(broken.add(2.0));
}

TEST(Refine, OptionsValidateThemselves) {
  RefineOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.threads = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("refine.threads"), std::string::npos);
  o = RefineOptions{};
  o.constraint_tolerance = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("constraint_tolerance"), std::string::npos);
}

// ---- leastLimitScales: whether any curve of the degree keeps a joint's limits ----

// One joint turning 28.444 deg in 8 s within 2 deg/s^2 (and 20 deg/s): a rest-to-rest motion of
// any shape can (bang-bang, 7.54 s at least), but not a curve of low degree at rest at both ends.
JointLimits oneJointLimits(double qdot_deg_s, double qddot_deg_s2) {
  JointLimits L;
  L.qdot_max = Eigen::VectorXd::Constant(1, qdot_deg_s * M_PI / 180);
  L.qddot_max = Eigen::VectorXd::Constant(1, qddot_deg_s2 * M_PI / 180);
  return L;
}

// At degree 6 the curve has one free control point P3, so the least factor is a 1-D minimum over
// it of the exact peaks (bernsteinMax): a golden-section search, independent of the LP. The LP's
// lower bound sits below it, its curve's exact peaks above, both within 1e-9 relative.
TEST(LimitScale, TheLinearProgramBracketsTheOneDimensionalMinimumAtDegreeSix) {
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(1), qf = Eigen::VectorXd::Constant(1, 28.444 * M_PI / 180);
  const BezierFormulation f = BezierFormulation::general(q0, qf, 6);
  const double T = 8;
  const JointLimits L = oneJointLimits(20, 2);
  auto factor = [&](double p3) {
    const BezierTrajectory<double> c(f.controlPoints(&p3), T);
    const auto b = c.exactBounds(0);
    return std::max(b.qdot.absMax() / L.qdot_max[0], b.qddot.absMax() / L.qddot_max[0]);
  };
  double a = -1, b = 2;  // rad: the factor is convex in P3 (a max of convex functions of it)
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 200; ++it) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (factor(c) < factor(d))
      b = d;
    else
      a = c;
  }
  const double least = factor(0.5 * (a + b));
  const std::vector<JointLimitScale> s = leastLimitScales(f, T, L, kLimitScaleSamples, true);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_LE(s[0].lower, least * (1 + 1e-12));
  EXPECT_GE(s[0].upper, least * (1 - 1e-12));
  EXPECT_LT(s[0].upper - s[0].lower, 1e-9 * least);  // per = 1: the LP is exact there
  EXPECT_GT(least, 1.0);  // degree 6 cannot: the certificate says so
  EXPECT_TRUE(s[0].unattainable());
}

// On every degree the curves take, the exchange rounds close the two bounds to 1e-5 relative or
// better (they stall at the double LP's accuracy) from the default start and from a 512-sample
// one, which agree; with the limits raised to the LP curve's own peaks (1e-9 above) the joint is
// attainable.
TEST(LimitScale, TheExchangeRoundsCloseTheBoundsOnEveryDegree) {
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(1, 0.3), qf = Eigen::VectorXd::Constant(1, 0.3 + 28.444 * M_PI / 180);
  for (int degree : {6, 8, 10, 12, 16, 20, 24}) {
    const BezierFormulation f = BezierFormulation::general(q0, qf, degree);
    const JointLimits L = oneJointLimits(5, 2);
    const JointLimitScale coarse = leastLimitScales(f, 8, L, kLimitScaleSamples, true).at(0);
    const JointLimitScale fine = leastLimitScales(f, 8, L, 512, true).at(0);
    for (const JointLimitScale& s : {coarse, fine}) {
      EXPECT_LE(s.lower, s.upper * (1 + 1e-12)) << degree;
      EXPECT_LE(s.upper - s.lower, 1e-5 * s.upper) << degree;
    }
    EXPECT_NEAR(coarse.lower, fine.lower, 1e-5 * fine.lower) << degree;
    const JointLimits raised = oneJointLimits(5 * coarse.upper * (1 + 1e-9), 2 * coarse.upper * (1 + 1e-9));
    EXPECT_FALSE(leastLimitScales(f, 8, raised).at(0).unattainable()) << degree;
  }
}

// Only the joints with a velocity or acceleration limit are solved, and neither the paper
// formulation nor a free end has a fixed curve to certify.
TEST(LimitScale, JointsWithoutLimitsAreLeftOutAndOnlyTheGeneralFixedEndIsCertified) {
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(2), qf = (Eigen::VectorXd(2) << 60 * M_PI / 180, 0.5).finished();
  JointLimits L;
  L.qdot_max = (Eigen::VectorXd(2) << 20 * M_PI / 180, HUGE_VAL).finished();
  L.qddot_max = (Eigen::VectorXd(2) << HUGE_VAL, HUGE_VAL).finished();
  const BezierFormulation f = BezierFormulation::general(q0, qf, 12);
  const std::vector<JointLimitScale> s = leastLimitScales(f, 4, L);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].joint, 0);
  EXPECT_EQ(s[0].peak_qddot, 0);
  // 60 deg in 4 s: a mean of 15 deg/s, which the peak exceeds.
  EXPECT_GT(s[0].lower * 20, 15);
  EXPECT_LE(s[0].lower, s[0].upper);
  EXPECT_NEAR(s[0].upper, s[0].peak_qdot / L.qdot_max[0], 1e-15);
  EXPECT_TRUE(leastLimitScales(BezierFormulation::paper(q0, qf), 4, L).empty());
  EXPECT_TRUE(leastLimitScales(BezierFormulation::general(q0, qf, 12, true), 4, L).empty());
  // Fewer samples than free control points: the first round takes as many as there are.
  EXPECT_NEAR(leastLimitScales(f, 4, L, 2, true).at(0).lower, leastLimitScales(f, 4, L, 64, true).at(0).lower,
              1e-5 * s[0].lower);
  EXPECT_THROW(leastLimitScales(f, 4, L, 1), std::invalid_argument);
  EXPECT_THROW(leastLimitScales(f, 4, L, 100001), std::invalid_argument);
  EXPECT_THROW(leastLimitScales(f, 0, L), std::invalid_argument);
  L.qdot_max.resize(3);
  EXPECT_THROW(leastLimitScales(f, 4, L), std::invalid_argument);
}

}  // namespace
}  // namespace aerom
