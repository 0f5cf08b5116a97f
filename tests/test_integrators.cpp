// Tests of aerom::integrators: Bezier trajectories, formulations, Eq. (20), base-pose integration.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "aerom/integrators.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

using test::paperRobot;
using test::randomVector;


using test::deg;

// The paper's case 2 motion (q0 -> qf, T = 20 s) on the straight-line quintic.
BezierTrajectory<double> case2Quintic() {
  const auto f = BezierFormulation::paper(deg({5, -10, 10, 20, -10, -20}), deg({-10, -20, 0, 0, 0, -40}));
  const Eigen::VectorXd x = f.straightLineDecision();
  return BezierTrajectory<double>(f.controlPoints(x.data()), 20.0);
}

// A curved degree-8 trajectory with interior points off the straight line: exercises all terms.
BezierTrajectory<double> curvedDegree8() {
  const auto f = BezierFormulation::general(deg({5, -10, 10, 20, -10, -20}), deg({-10, -20, 0, 0, 0, -40}), 8);
  Eigen::VectorXd x = f.straightLineDecision();
  std::mt19937 rng(11);
  x += randomVector(rng, x.size(), -0.4, 0.4);
  return BezierTrajectory<double>(f.controlPoints(x.data()), 20.0);
}

double attitudeError(const BasePose<double>& a, const BasePose<double>& b) {
  return logSO3<double>(a.attitude.normalized().toRotationMatrix().transpose() *
                        b.attitude.normalized().toRotationMatrix())
      .norm();
}

TEST(Bezier, DerivativesMatchFiniteDifferences) {
  const BezierTrajectory<double> c = curvedDegree8();
  Eigen::VectorXd q(6), qd(6), qdd(6), qp(6), qm(6), qdp(6), qdm(6);
  // h = 1e-4 s on a degree-8 polynomial over 20 s: truncation ~h^2 |q'''| ~ 1e-8 * 1e-3, rounding
  // ~eps |q| / h ~ 1e-12; 1e-9 bounds both.
  const double h = 1e-4;
  for (double t : {0.7, 5.0, 13.3, 19.1}) {
    c.evaluate(t, &q, &qd, &qdd);
    c.evaluate(t + h, &qp, &qdp);
    c.evaluate(t - h, &qm, &qdm);
    EXPECT_LT(((qp - qm) / (2 * h) - qd).norm(), 1e-9);
    EXPECT_LT(((qdp - qdm) / (2 * h) - qdd).norm(), 1e-9);
  }
}

TEST(Bezier, EndConditionsAreExactInBothFormulations) {
  const Eigen::VectorXd q0 = deg({-10, 30, 40, 60, 30, 75}), qf = deg({10, 20, 50, 75, 45, 90});
  std::mt19937 rng(12);
  for (int degree : {5, 6, 8, 11}) {
    const auto f = degree == 5 ? BezierFormulation::paper(q0, qf) : BezierFormulation::general(q0, qf, degree);
    const Eigen::VectorXd x = randomVector(rng, f.decisionSize(), -1, 1);
    const BezierTrajectory<double> c(f.controlPoints(x.data()), 20.0);
    Eigen::VectorXd q(6), qd(6), qdd(6);
    c.evaluate(0.0, &q, &qd, &qdd);
    EXPECT_EQ(q, q0);
    EXPECT_EQ(qd, Eigen::VectorXd::Zero(6));
    EXPECT_EQ(qdd, Eigen::VectorXd::Zero(6));
    c.evaluate(20.0, &q, &qd, &qdd);
    EXPECT_EQ(qd, Eigen::VectorXd::Zero(6));
    EXPECT_EQ(qdd, Eigen::VectorXd::Zero(6));
    if (degree == 5)
      EXPECT_EQ(q, x);  // the paper's decision variables are q(t_f)
    else
      EXPECT_EQ(q, qf);
    EXPECT_EQ(f.decisionFromControlPoints(c.controlPoints()), x);
  }
}

TEST(Bezier, FreeEndMakesTheFinalConfigurationADecision) {
  // With a free end q(T) is a decision in the general formulation too (after the interior points
  // of each joint), the end derivatives still vanish, and the linear basis is the same map as
  // controlPoints.
  const Eigen::VectorXd q0 = deg({-10, 30, 40, 60, 30, 75}), guess = deg({10, 20, 50, 75, 45, 90});
  std::mt19937 rng(7);
  for (int degree : {5, 7, 10}) {
    const auto f = degree == 5 ? BezierFormulation::paper(q0, guess, true) : BezierFormulation::general(q0, guess, degree, true);
    const int per = degree == 5 ? 1 : degree - 4;
    ASSERT_EQ(f.decisionSize(), 6 * per);
    const Eigen::VectorXd x = randomVector(rng, f.decisionSize(), -1, 1);
    const BezierTrajectory<double> c(f.controlPoints(x.data()), 20.0);
    Eigen::VectorXd q(6), qd(6), qdd(6);
    c.evaluate(20.0, &q, &qd, &qdd);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(q[i], x[i * per + per - 1]);
    EXPECT_EQ(qd, Eigen::VectorXd::Zero(6));
    EXPECT_EQ(qdd, Eigen::VectorXd::Zero(6));
    EXPECT_EQ(f.decisionFromControlPoints(c.controlPoints()), x);
    for (int d = 0; d <= 2; ++d)
      for (double u : {0.0, 0.3, 0.77, 1.0}) {
        const DecisionBasis b = f.basis(20.0, d, u);
        c.evaluate(20.0 * u, &q, &qd, &qdd);
        const Eigen::VectorXd& want = d == 0 ? q : d == 1 ? qd : qdd;
        for (int i = 0; i < 6; ++i)
          EXPECT_NEAR(b.w.dot(x.segment(i * per, per)) + b.c[i], want[i], 1e-13) << "degree " << degree << " d " << d;
      }
    // The straight line ends at the guess.
    const Eigen::VectorXd line = f.straightLineDecision();
    const BezierTrajectory<double> l(f.controlPoints(line.data()), 20.0);
    l.evaluate(20.0, &q);
    EXPECT_LT((q - guess).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Bezier, StraightLineIsTheSameCurveInEveryDegree) {
  const BezierTrajectory<double> quintic = case2Quintic();
  const auto f9 = BezierFormulation::general(deg({5, -10, 10, 20, -10, -20}), deg({-10, -20, 0, 0, 0, -40}), 9);
  const Eigen::VectorXd x9 = f9.straightLineDecision();
  const BezierTrajectory<double> c9(f9.controlPoints(x9.data()), 20.0);
  Eigen::VectorXd a(6), b(6), ad(6), bd(6);
  for (double t = 0; t <= 20.0; t += 0.37) {
    quintic.evaluate(t, &a, &ad);
    c9.evaluate(t, &b, &bd);
    EXPECT_LT((a - b).norm(), 1e-15);
    EXPECT_LT((ad - bd).norm(), 1e-16);
  }
}

TEST(Bezier, BernsteinMaxOfCoefficientsThatAreNotFiniteIsNaNAtOnce) {
  // A NaN hull never prunes, so the branch and bound split every half down to its depth limit
  // (2^50 halves): a refine step of SLSQP's to NaN control points hung the plan there.
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -inf}) {
    const double c[] = {0.0, 1.0, bad, 0.5, -0.25, 0.0};
    EXPECT_TRUE(std::isnan(bernsteinMax(c, 5).value)) << bad;
    EXPECT_TRUE(std::isnan(bernsteinMax(c, 5, 0.0).value)) << bad;
  }
  const double finite[] = {0.0, 1.0, 2.0, 0.5, -0.25, 0.0};
  EXPECT_TRUE(std::isfinite(bernsteinMax(finite, 5).value));
}

TEST(Bezier, BoundsContainSampledValuesAndExactBoundsAreAttained) {
  const BezierTrajectory<double> c = curvedDegree8();
  Eigen::VectorXd q(6), qd(6), qdd(6);
  for (int i = 0; i < 6; ++i) {
    const auto hull = c.hullBounds(i), exact = c.exactBounds(i);
    double qlo = 1e9, qhi = -1e9, vlo = 1e9, vhi = -1e9, alo = 1e9, ahi = -1e9;
    for (int k = 0; k <= 20000; ++k) {
      c.evaluate(20.0 * k / 20000, &q, &qd, &qdd);
      qlo = std::min(qlo, q[i]), qhi = std::max(qhi, q[i]);
      vlo = std::min(vlo, qd[i]), vhi = std::max(vhi, qd[i]);
      alo = std::min(alo, qdd[i]), ahi = std::max(ahi, qdd[i]);
    }
    // Exact extrema bound every sample (up to rounding of the evaluation, 1e-15 relative) ...
    EXPECT_LE(exact.q.lo, qlo + 1e-15);
    EXPECT_GE(exact.q.hi, qhi - 1e-15);
    EXPECT_LE(exact.qdot.lo, vlo + 1e-16);
    EXPECT_GE(exact.qdot.hi, vhi - 1e-16);
    EXPECT_LE(exact.qddot.lo, alo + 1e-17);
    EXPECT_GE(exact.qddot.hi, ahi - 1e-17);
    // ... and are attained: a grid of step dt misses an interior extremum of f by at most
    // max|f''| dt^2 / 8 (f'' of q from the exact bounds, of qdot from the hull of third differences).
    const double dt = 20.0 / 20000;
    const Eigen::MatrixXd& D2 = c.secondDifferences();
    double third = 0;
    for (int j = 0; j + 1 < D2.cols(); ++j) third = std::max(third, std::abs(D2(i, j + 1) - D2(i, j)));
    third *= (c.degree() - 2) / std::pow(20.0, 3);
    const double miss_q = exact.qddot.absMax() * dt * dt / 8 + 1e-15;
    const double miss_v = third * dt * dt / 8 + 1e-16;
    EXPECT_LE(qlo - exact.q.lo, miss_q);
    EXPECT_LE(exact.q.hi - qhi, miss_q);
    EXPECT_LE(vlo - exact.qdot.lo, miss_v);
    EXPECT_LE(exact.qdot.hi - vhi, miss_v);
    // Convex hull contains the exact range.
    EXPECT_LE(hull.q.lo, exact.q.lo);
    EXPECT_GE(hull.q.hi, exact.q.hi);
    EXPECT_LE(hull.qdot.lo, exact.qdot.lo);
    EXPECT_GE(hull.qdot.hi, exact.qdot.hi);
    EXPECT_LE(hull.qddot.lo, exact.qddot.lo);
    EXPECT_GE(hull.qddot.hi, exact.qddot.hi);
  }
}

TEST(Bezier, MinimumDurationMatchesTheQuinticClosedForm) {
  // s(u) = 10u^3 - 15u^4 + 6u^5: max s' = 15/8 (u = 1/2), max |s''| = 10/sqrt(3) (u = (3 -+ sqrt 3)/6).
  const BezierTrajectory<double> c = case2Quintic();
  const Eigen::VectorXd dq = deg({-15, -10, -10, -20, 10, -20}).cwiseAbs();
  Eigen::VectorXd vmax = Eigen::VectorXd::Constant(6, 0.05), amax = Eigen::VectorXd::Constant(6, 0.01);
  const double expected =
      std::max(15.0 / 8.0 * dq.maxCoeff() / 0.05, std::sqrt(10.0 / std::sqrt(3.0) * dq.maxCoeff() / 0.01));
  EXPECT_NEAR(minimumDuration(c, vmax, amax), expected, 1e-12 * expected);
  // And at that duration the exact bounds touch the limits.
  const BezierTrajectory<double> tight(c.controlPoints(), expected);
  double vpeak = 0, apeak = 0;
  for (int i = 0; i < 6; ++i) {
    vpeak = std::max(vpeak, tight.exactBounds(i).qdot.absMax() / vmax[i]);
    apeak = std::max(apeak, tight.exactBounds(i).qddot.absMax() / amax[i]);
  }
  EXPECT_NEAR(std::max(vpeak, apeak), 1.0, 1e-12);
}

TEST(Bezier, JetsPassThrough) {
  using Jet = ceres::Jet<double, 2>;
  const auto f = BezierFormulation::general(deg({1, 2, 3, 4, 5, 6}), deg({6, 5, 4, 3, 2, 1}), 7);
  std::vector<Jet> x(f.decisionSize());
  for (size_t k = 0; k < x.size(); ++k) x[k] = Jet(0.1 * k);
  x[0].v[0] = 1;  // joint 1, P_13
  x[1].v[1] = 1;  // joint 1, P_14
  const BezierTrajectory<Jet> c(f.controlPoints(x.data()), 4.0);
  VecX<Jet> q(6);
  c.evaluate(1.0, &q);
  // dq_1/dP_13 = b_{3,7}(u), dq_1/dP_14 = b_{4,7}(u), u = 1/4.
  const double u = 0.25;
  EXPECT_NEAR(q[0].v[0], 35 * std::pow(u, 3) * std::pow(1 - u, 4), 1e-15);
  EXPECT_NEAR(q[0].v[1], 35 * std::pow(u, 4) * std::pow(1 - u, 3), 1e-15);
  EXPECT_EQ(q[1].v[0], 0.0);
}

// ---------------------------------------------------------------------------------------------

BasePose<double> referenceFinal(const RobotModel& m, const BezierTrajectory<double>& c) {
  IntegratorSettings s;
  s.kind = IntegratorKind::LieRkmk4;
  s.steps = 6400;
  return integrateBasePose(m, c, BaseMode::Free, {}, s, {}).pose.back();
}

double observedRatio(IntegratorKind kind, std::vector<int> steps_list = {25, 50, 100}) {
  const RobotModel m = paperRobot();
  const BezierTrajectory<double> c = curvedDegree8();
  const BasePose<double> ref = referenceFinal(m, c);
  IntegratorSettings s;
  s.kind = kind;
  std::vector<double> err;
  for (int steps : steps_list) {
    s.steps = steps;
    const BasePose<double> x = integrateBasePose(m, c, BaseMode::Free, {}, s, {}).pose.back();
    err.push_back(attitudeError(x, ref) + (x.position - ref.position).norm());
  }
  return std::sqrt(err[0] / err[1] * err[1] / err[2]);  // geometric mean of the two ratios
}

TEST(BasePose, Rk4IsFourthOrder) {
  // Error ratio per halving of the step: 2^4 = 16 for a 4th-order method.
  const double r = observedRatio(IntegratorKind::Rk4);
  EXPECT_GT(r, 12.0);
  EXPECT_LT(r, 20.0);
}

TEST(BasePose, LieRkmk4IsFourthOrder) {
  const double r = observedRatio(IntegratorKind::LieRkmk4);
  EXPECT_GT(r, 12.0);
  EXPECT_LT(r, 20.0);
}

TEST(BasePose, Magnus4IsFourthOrderAndKeepsTheComExactly) {
  const double r = observedRatio(IntegratorKind::Magnus4);
  EXPECT_GT(r, 12.0);
  EXPECT_LT(r, 20.0);
  const RobotModel m = paperRobot();
  const BezierTrajectory<double> c = curvedDegree8();
  IntegratorSettings s;
  s.kind = IntegratorKind::Magnus4;
  s.steps = 50;
  const BasePoseSolution sol = integrateBasePose(m, c, BaseMode::Free, {}, s, {});
  // Position from the CoM invariant: its drift is rounding only (|r_g| ~ 0.1 m, ~1e2 products).
  EXPECT_LT(driftMeasures(m, c, sol).com_drift, 1e-14);
  // 4th order with an error constant like RK4's: ~3e-8 rad at 50 steps on this curve.
  EXPECT_LT(attitudeError(sol.pose.back(), referenceFinal(m, c)), 1e-7);
}

TEST(BasePose, Magnus6IsSixthOrder) {
  // Error ratio 2^6 = 64 per halving; coarse steps keep the errors well above rounding.
  const double r = observedRatio(IntegratorKind::Magnus6, {10, 20, 40});
  EXPECT_GT(r, 48.0);
  EXPECT_LT(r, 80.0);
}

TEST(BasePose, CvodeAtTightToleranceAgreesWithFixedStepMethods) {
  const RobotModel m = paperRobot();
  const BezierTrajectory<double> c = curvedDegree8();
  const BasePose<double> ref = referenceFinal(m, c);
  IntegratorSettings s;
  s.rtol = 1e-12;
  s.atol = 1e-14;
  for (auto kind : {IntegratorKind::CvodeAdams, IntegratorKind::CvodeBdf}) {
    s.kind = kind;
    const BasePoseSolution sol = integrateBasePose(m, c, BaseMode::Free, {}, s, {0.0, 10.0, 20.0});
    ASSERT_EQ(sol.pose.size(), 3u);
    // rtol 1e-12 on O(0.1) states, ~1e3 steps: global error below ~1e-9; RK4 at 6400 steps has
    // ~err(100 steps) / 64^4 ~ 1e-14.
    EXPECT_LT(attitudeError(sol.pose.back(), ref), 1e-9) << integratorName(kind);
    EXPECT_LT((sol.pose.back().position - ref.position).norm(), 1e-9) << integratorName(kind);
  }
  s.kind = IntegratorKind::Rk4;
  s.steps = 6400;
  const BasePose<double> rk = integrateBasePose(m, c, BaseMode::Free, {}, s, {}).pose.back();
  EXPECT_LT(attitudeError(rk, ref), 1e-12);
}

TEST(BasePose, DriftMeasuresAtDefaultSettings) {
  const RobotModel m = paperRobot();
  const BezierTrajectory<double> c = curvedDegree8();
  std::vector<double> samples;
  for (int k = 0; k <= 200; ++k) samples.push_back(0.1 * k);
  for (auto kind : {IntegratorKind::CvodeAdams, IntegratorKind::CvodeBdf, IntegratorKind::Rk4,
                    IntegratorKind::LieRkmk4}) {
    IntegratorSettings s;  // defaults: rtol 1e-10, atol 1e-12, 200 fixed steps
    s.kind = kind;
    const BasePoseSolution sol = integrateBasePose(m, c, BaseMode::Free, {}, s, samples);
    const DriftMeasures d = driftMeasures(m, c, sol);
    // Global error <~ (steps ~ 1e2..1e3) x (local tolerance 1e-10 x |state| <= 1): 1e-7 bounds it.
    EXPECT_LT(d.com_drift, 1e-7) << integratorName(kind);
    EXPECT_LT(d.quaternion_norm_drift, 1e-7) << integratorName(kind);
    if (kind == IntegratorKind::LieRkmk4) {
      EXPECT_LT(d.quaternion_norm_drift, 1e-14);  // on SO(3) to rounding
    }
  }
}

TEST(BasePose, TwoBodyPlanarClosedFormRotation) {
  // Rotation about the fixed z axis: theta0(T) = -(I1 + mu l^2) / (I0 + I1 + mu l^2) * (qf - q0).
  const std::string xml = test::kPlanarTwoBodyUrdf;
  const RobotModel m = loadRobotUrdfString(xml, "planar.urdf").model;
  const double mu = 5.0 * 2.0 / 7.0, l = 0.7;
  const double ratio = (0.05 + mu * l * l) / (0.8 + 0.05 + mu * l * l);
  Eigen::VectorXd q0(1), qf(1);
  q0 << 0.2;
  qf << 1.5;
  const auto f = BezierFormulation::paper(q0, qf);
  const Eigen::VectorXd x = f.straightLineDecision();
  const BezierTrajectory<double> c(f.controlPoints(x.data()), 3.0);
  for (auto kind : {IntegratorKind::CvodeAdams, IntegratorKind::CvodeBdf, IntegratorKind::Rk4,
                    IntegratorKind::LieRkmk4}) {
    IntegratorSettings s;
    s.kind = kind;
    const BasePose<double> end = integrateBasePose(m, c, BaseMode::Free, {}, s, {0.0, 3.0}).pose.back();
    const Vec3<double> rv = logSO3<double>(end.attitude.normalized().toRotationMatrix());
    // CVODE at rtol 1e-10 over ~1e2 steps: 1e-8; fixed-step 200 steps on a degree-4 rate: ~1e-12.
    EXPECT_NEAR(rv.z(), -ratio * 1.3, 1e-8) << integratorName(kind);
    EXPECT_NEAR(rv.x(), 0.0, 1e-12);
    EXPECT_NEAR(rv.y(), 0.0, 1e-12);
  }
}

TEST(BasePose, FixedBaseIntegratesNothing) {
  const RobotModel m = paperRobot();
  BasePose<double> x0;
  x0.position = Vec3<double>(1, 2, 3);
  x0.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3<double>::UnitY()));
  for (auto kind : {IntegratorKind::CvodeAdams, IntegratorKind::Rk4}) {
    IntegratorSettings s;
    s.kind = kind;
    const BasePoseSolution sol = integrateBasePose(m, case2Quintic(), BaseMode::Fixed, x0, s, {0.0, 20.0});
    EXPECT_EQ(sol.pose.back().position, x0.position);
    EXPECT_EQ(sol.pose.back().attitude.coeffs(), x0.attitude.coeffs());
  }
}

TEST(BasePose, CvodeFailuresComeBackAsErrors) {
  const RobotModel m = paperRobot();
  IntegratorSettings s;
  s.max_steps = 1;
  try {
    integrateBasePose(m, case2Quintic(), BaseMode::Free, {}, s, {0.0, 20.0});
    ADD_FAILURE() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    EXPECT_NE(std::string(e.what()).find("max_steps"), std::string::npos) << e.what();
  }
  // The tightest relative tolerance IsValid accepts with an absolute one of 1e-300: CVODE's own
  // failure (the error test fails at h = hmin), with its flag name (freed after use).
  s.max_steps = 20000;
  s.rtol = 1e-15;
  s.atol = 1e-300;
  try {
    integrateBasePose(m, case2Quintic(), BaseMode::Free, {}, s, {0.0, 20.0});
    ADD_FAILURE() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    EXPECT_NE(std::string(e.what()).find("CV_ERR_FAILURE"), std::string::npos) << e.what();
  }
  // Below that, IsValid refuses before CVODE starts.
  s.rtol = 1e-30;
  std::string why;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "integrator.rtol: must be in [1e-15, 1)");
}

TEST(BasePose, JetsPassThroughRk4) {
  // d(final attitude)/d(one interior control point) by Jets through RK4 vs central differences of
  // the same discrete map (so the only error is the difference quotient's, ~h^2 and eps/h).
  using Jet = ceres::Jet<double, 1>;
  const RobotModel m = paperRobot();
  const RobotModelTpl<Jet> mj = m.cast<Jet>();
  const auto f = BezierFormulation::general(deg({5, -10, 10, 20, -10, -20}), deg({-10, -20, 0, 0, 0, -40}), 7);
  const Eigen::VectorXd x = f.straightLineDecision();
  std::vector<Jet> xj(x.size());
  for (int k = 0; k < x.size(); ++k) xj[k] = Jet(x[k]);
  xj[3].v[0] = 1.0;
  const BezierTrajectory<Jet> cj(f.controlPoints(xj.data()), 20.0);
  BaseTwistSignal<Jet> sj(mj, cj, BaseMode::Free);
  const BasePose<Jet> endj = integrateFixedStep<Jet>(sj, BasePose<Jet>{}, IntegratorKind::Rk4, 50).back();
  auto finalZ = [&](double delta) {
    Eigen::VectorXd xp = x;
    xp[3] += delta;
    const BezierTrajectory<double> c(f.controlPoints(xp.data()), 20.0);
    BaseTwistSignal<double> s(m, c, BaseMode::Free);
    return integrateFixedStep<double>(s, BasePose<double>{}, IntegratorKind::Rk4, 50).back();
  };
  const double h = 1e-6;
  const BasePose<double> p = finalZ(h), mm = finalZ(-h);
  for (int r = 0; r < 3; ++r)
    EXPECT_NEAR(endj.position[r].v[0], (p.position[r] - mm.position[r]) / (2 * h), 1e-9);
  EXPECT_NEAR(endj.attitude.z().v[0], (p.attitude.z() - mm.attitude.z()) / (2 * h), 1e-9);
}

TEST(Bezier, BernsteinMaxIsCertifiedAgainstDenseSampling) {
  // Random polynomials of degree 2..14: the branch-and-bound maximum is never below any sampled
  // value (beyond rounding) and is attained (the value at its location matches).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const int deg = 2 + trial % 13;
    std::vector<double> c(deg + 1);
    for (auto& v : c) v = U(rng);
    const BernsteinMax m = bernsteinMax(c.data(), deg);
    double sampled = -HUGE_VAL;
    double b[kMaxBezierDegree + 1];
    auto value = [&](double u) {
      detail::bernsteinBasis(deg, u, b);
      double s = 0;
      for (int j = 0; j <= deg; ++j) s += c[j] * b[j];
      return s;
    };
    for (int k = 0; k <= 20000; ++k) sampled = std::max(sampled, value(k / 20000.0));
    EXPECT_GE(m.value, sampled - 1e-14) << "trial " << trial;
    EXPECT_NEAR(value(m.u), m.value, 1e-14) << "trial " << trial;
    // With a floor above the maximum the hull certificate answers without the exact value.
    EXPECT_LE(bernsteinMax(c.data(), deg, m.value + 0.1).value, m.value + 0.1);
  }
}

TEST(Bezier, RestrictionIsTheSameCurveOnTheWindow) {
  // bernsteinRestrict(c, [a, b]) evaluated at s is the curve at a + s (b - a), for random
  // polynomials and windows, to rounding; invalid windows are refused.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1), V(0, 1);
  double b[kMaxBezierDegree + 1];
  auto value = [&](const double* c, int deg, double u) {
    detail::bernsteinBasis(deg, u, b);
    double s = 0;
    for (int j = 0; j <= deg; ++j) s += c[j] * b[j];
    return s;
  };
  for (int trial = 0; trial < 200; ++trial) {
    const int deg = 1 + trial % kMaxBezierDegree;
    std::vector<double> c(deg + 1), piece(deg + 1);
    for (auto& v : c) v = U(rng);
    double lo = V(rng), hi = V(rng);
    if (lo > hi) std::swap(lo, hi);
    if (trial % 7 == 0) lo = 0;
    if (trial % 11 == 0) hi = 1;
    if (!(lo < hi)) continue;
    bernsteinRestrict(c.data(), deg, lo, hi, piece.data());
    for (int k = 0; k <= 20; ++k) {
      const double s = k / 20.0;
      EXPECT_NEAR(value(piece.data(), deg, s), value(c.data(), deg, lo + s * (hi - lo)), 1e-13) << "trial " << trial;
    }
  }
  double out[3];
  const double c[3] = {0, 1, 0};
  EXPECT_THROW(bernsteinRestrict(c, 2, 0.5, 0.5, out), std::invalid_argument);
  EXPECT_THROW(bernsteinRestrict(c, 2, -0.1, 0.5, out), std::invalid_argument);
}

}  // namespace
}  // namespace aerom
