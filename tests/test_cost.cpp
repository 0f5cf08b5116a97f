// Tests of aerom::cost: gradient checks of every functor, the non-smooth norm at zero, weights
// and units, CVODE quadrature against Gauss-Legendre.
#include <ceres/dynamic_cost_function_to_functor.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <limits>
#include <memory>

#include "aerom/cost.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {


using test::deg;

const RobotModel& robot() {
  static const RobotModel m = test::paperRobot();
  return m;
}

// Case 3 like: free base, initial attitude off the target, both Gamma terms, base and EE targets.
PlanningProblem case3Problem(BezierFormulation f, NormKind norm) {
  PlanningProblem p(robot(), std::move(f), 20.0);
  p.base_initial.attitude = Eigen::Quaterniond(rotationFromRpy<double>(Vec3<double>(-5, 5, -5) * kRadPerDeg));
  p.base_reference = BasePose<double>{};
  p.base_desired = BasePose<double>{};
  Placement<double> ee;
  ee.t = Vec3<double>(0.8, 0.1, -1.1);
  p.ee_desired = ee;
  p.norm = norm;
  p.integrator.steps = 40;  // enough for derivatives; accuracy is not what is checked here
  p.quadrature.panels = 8;
  // Tight velocity limits so that the limit functor is active at the test points.
  p.limits.qdot_max = Eigen::VectorXd::Constant(6, 0.01);
  p.limits.qddot_max = Eigen::VectorXd::Constant(6, 0.001);
  return p;
}

template <typename F>
void expectGradientOk(const PlanningProblem& p, const Eigen::VectorXd& x) {
  SCOPED_TRACE(typeid(F).name());
  std::unique_ptr<ceres::CostFunction> cf(makeCostFunction<F>(p));
  // GradientChecker differentiates by Ridders' extrapolation; its default first step (1e-2
  // relative) straddles the kinks of the hull-violation terms, so start it at 1e-4.
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  ceres::GradientChecker checker(cf.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
  ceres::GradientChecker::ProbeResults results;
  const double* params[] = {x.data()};
  // Ridders' extrapolation of smooth O(1)-scaled maps reaches ~1e-10 relative; 1e-6 leaves a wide
  // margin while any wrong derivative term shows as an O(1) relative error.
  EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;
  EXPECT_TRUE(results.jacobians[0].allFinite());
  EXPECT_GT(results.jacobians[0].norm(), 0.0) << "a gradient check on an identically zero Jacobian proves nothing";
}

class CostGradients : public ::testing::TestWithParam<int> {};

TEST_P(CostGradients, EveryFunctorPassesTheGradientChecker) {
  // Both formulations, every norm, random non-degenerate points.
  const int degree = GetParam();
  const Eigen::VectorXd q0 = deg({-10, 30, 40, 60, 30, 75}), qf = deg({10, 20, 50, 75, 45, 90});
  BezierFormulation f = degree == 5 ? BezierFormulation::paper(q0, qf) : BezierFormulation::general(q0, qf, degree);
  std::mt19937 rng(21 + degree);
  for (NormKind norm : {NormKind::Paper, NormKind::Smooth, NormKind::Squared}) {
    const PlanningProblem p = case3Problem(f, norm);
    Eigen::VectorXd x = f.straightLineDecision() + test::randomVector(rng, f.decisionSize(), -0.2, 0.2);
    expectGradientOk<Gamma1Functor>(p, x);
    expectGradientOk<Gamma2Functor>(p, x);
    expectGradientOk<BaseEndResidualFunctor>(p, x);
    expectGradientOk<EndEffectorResidualFunctor>(p, x);
    expectGradientOk<LimitViolationFunctor>(p, x);
    if (degree == 5) expectGradientOk<JointEndResidualFunctor>(p, x);  // identically zero in the general one
  }
}
INSTANTIATE_TEST_SUITE_P(Formulations, CostGradients, ::testing::Values(5, 7));

// baseAngleTurned against the planar closed form (the base turns at w0 = -k qdot about the fixed
// z axis, k = (I1 + mu l^2) / (I0 + I1 + mu l^2)): k |q(T) - q(0)| for a motion that only goes
// forward, through more than two turns of the base; k int |qdot| for one that turns back, against a
// fine trapezoid of the same closed form; zero for a fixed base.
TEST(Cost, TheAngleTheBaseTurnsCountsEveryTurn) {
  const RobotModel m = loadRobotUrdfString(test::kPlanarTwoBodyUrdf, "planar.urdf").model;
  const double mu = 5.0 * 2.0 / 7.0, l = 0.7, k = (0.05 + mu * l * l) / (0.8 + 0.05 + mu * l * l);
  const double T = 4.0;
  Eigen::MatrixXd forward(1, 6);
  forward << 0, 0, 0, 20, 20, 20;  // the quintic: qdot >= 0, 20 rad (the base turns 1.5 turns)
  const BezierTrajectory<double> f(forward, T);
  EXPECT_NEAR(baseAngleTurned(m, f, BaseMode::Free), k * 20.0, 1e-12 * k * 20.0);
  EXPECT_EQ(baseAngleTurned(m, f, BaseMode::Fixed), 0.0);
  Eigen::MatrixXd back_and_forth(1, 8);
  back_and_forth << 0, 0, 0, 9, -6, 4, 4, 4;  // qdot changes sign twice
  const BezierTrajectory<double> b(back_and_forth, T);
  const int samples = 2000000;
  double reference = 0, previous = 0, kink_slopes = 0;  // kink_slopes: sum of |w0'| where qdot = 0
  Eigen::VectorXd q(1), qd(1), qdd(1), qd_before(1);
  for (int i = 0; i <= samples; ++i) {
    b.evaluate(T * i / samples, &q, &qd, &qdd);
    const double speed = k * std::abs(qd[0]);
    if (i > 0) reference += 0.5 * (speed + previous) * T / samples;  // error ~ (T / samples)^2
    if (i > 0 && qd[0] * qd_before[0] < 0) kink_slopes += k * std::abs(qdd[0]);
    previous = speed;
    qd_before = qd;
  }
  ASSERT_GT(kink_slopes, 0);
  const double turned = baseAngleTurned(m, b, BaseMode::Free);
  EXPECT_GT(turned, k * 4.0 + 0.1);  // more than the net turn k (q(T) - q(0)): it turns back
  // The rule is exact but for the kinks of |w0|: on the panel holding one, |w0| is its smooth
  // extension plus a wedge 2 |w0'| (t* - t)+, whose integral and whose quadrature both lie in
  // [0, 2 |w0'| h^2]. So the error is at most 2 h^2 sum |w0'| (h the panel), which the reference's
  // own error, ~(T / samples)^2, does not approach.
  for (int panels : {400, 4000}) {
    const double h = T / panels;
    EXPECT_NEAR(baseAngleTurned(m, b, BaseMode::Free, panels), reference, 2 * h * h * kink_slopes) << panels;
  }
}

TEST(Cost, GeneralFormulationPinsTheEndExactly) {
  const auto f = BezierFormulation::general(deg({1, 2, 3, 4, 5, 6}), deg({6, 5, 4, 3, 2, 1}), 8);
  const PlanningProblem p = case3Problem(f, NormKind::Smooth);
  std::mt19937 rng(3);
  const Eigen::VectorXd x = test::randomVector(rng, f.decisionSize(), -1, 1);
  EXPECT_EQ(evaluateCostTerms(p, x.data()).dq, Eigen::VectorXd::Zero(6));
}

TEST(Cost, JacobiansFromTermsAlreadyComputedAreTheSameBits) {
  // evaluateCostJacobians given the terms at x (what SLSQP's line search already evaluated) must
  // be the very computation without them: the refine's path through NLopt depends on every bit.
  const auto f = BezierFormulation::general(deg({1, 2, 3, 4, 5, 6}), deg({6, 5, 4, 3, 2, 1}), 8);
  PlanningProblem p = case3Problem(f, NormKind::Paper);
  p.gamma2_weight = 0.5;
  ASSERT_TRUE(costJacobiansAvailable(p));
  std::mt19937 rng(5);
  const Eigen::VectorXd x = test::randomVector(rng, f.decisionSize(), -0.5, 0.5);
  const CostJacobians fresh = evaluateCostJacobians(p, x.data());
  const CostJacobians kept = evaluateCostJacobians(p, x.data(), evaluateCostTerms<double>(p, p.model(), x.data()));
  EXPECT_EQ(kept.terms.objective(), fresh.terms.objective());
  EXPECT_EQ(kept.terms.base_error, fresh.terms.base_error);
  EXPECT_EQ(kept.terms.ee_error, fresh.terms.ee_error);
  EXPECT_EQ(kept.objective, fresh.objective);
  EXPECT_EQ(kept.base_error, fresh.base_error);
  EXPECT_EQ(kept.ee_error, fresh.ee_error);
  ASSERT_EQ(kept.node_rotation_jacobian.size(), fresh.node_rotation_jacobian.size());
  for (size_t k = 0; k < kept.node_rotation_jacobian.size(); ++k)
    EXPECT_EQ(kept.node_rotation_jacobian[k], fresh.node_rotation_jacobian[k]) << "node " << k;
  EXPECT_GT(fresh.objective.norm(), 0.0);
  // Terms of another discretization (another node count) are refused, not silently used.
  PlanningProblem coarse = p;
  coarse.quadrature.panels = 4;
  EXPECT_THROW(evaluateCostJacobians(p, x.data(), evaluateCostTerms<double>(coarse, p.model(), x.data())),
               std::invalid_argument);
}

TEST(Cost, PaperNormAtZeroDeviationHasNoNanJacobian) {
  // q0 = qf and x = q0: the arm does not move, the base stays at its reference (case 2 starts here
  // at t = 0): every integrand is exactly zero, where ||.|| has no derivative.
  const Eigen::VectorXd q0 = deg({5, -10, 10, 20, -10, -20});
  const auto f = BezierFormulation::paper(q0, q0);
  PlanningProblem p(robot(), f, 20.0);
  p.norm = NormKind::Paper;
  const Eigen::VectorXd x = q0;
  for (auto make : {&makeCostFunction<Gamma1Functor>, &makeCostFunction<Gamma2Functor>}) {
    std::unique_ptr<ceres::CostFunction> cf(make(p));
    double r = -1;
    Eigen::VectorXd J(6);
    double* jac[] = {J.data()};
    const double* params[] = {x.data()};
    ASSERT_TRUE(cf->Evaluate(params, &r, jac));
    // q(t) - q0 is zero up to the rounding of sum_j b_j(u) = 1 (~1e-17 rad), weighted by 114.6 and
    // integrated over 20 s.
    EXPECT_LT(r, 1e-12);
    EXPECT_TRUE(J.allFinite()) << J.transpose();
  }
}

TEST(Cost, PaperNormOfAJetAtExactZeroHasZeroDerivative) {
  using Jet = ceres::Jet<double, 3>;
  const Jet x[3] = {Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2)};
  const double w[3] = {1, 2, 3};
  const Jet n = weightedNorm(x, w, 3, NormKind::Paper, 0.0);
  EXPECT_EQ(n.a, 0.0);
  EXPECT_TRUE(n.v.allFinite());
  EXPECT_EQ(n.v.norm(), 0.0);
  const Jet s = weightedNorm(x, w, 3, NormKind::Smooth, 1e-6);
  EXPECT_NEAR(s.a, 1e-6, 1e-22);
  EXPECT_TRUE(s.v.allFinite());
}

TEST(Cost, WeightsAndUnits) {
  // A constant 0.5 deg deviation of one joint held for T = 1 s, M2 = diag(1/sin(pi/360)).
  // Documented norm ||x||_M = ||M x||: Gamma_2 = (pi/360) / sin(pi/360) = 1.0000126926... ("1").
  // (The other reading, sqrt(x^T M x), would give sqrt(114.59) * pi/360 = 0.0934.)
  const Eigen::VectorXd c = deg({10, 20, 30, 40, 50, 60});
  const auto f = BezierFormulation::paper(c, c);
  PlanningProblem p(robot(), f, 1.0);
  p.mode = BaseMode::Fixed;
  Eigen::VectorXd ref = c;
  ref[2] -= 0.5 * kRadPerDeg;
  p.q_reference = ref;
  p.gamma1_weight = 0;
  const Eigen::VectorXd x = c;
  const double expected = (M_PI / 360) / std::sin(M_PI / 360);
  // Constant integrand: Gauss-Legendre is exact but for rounding, and the rounding is that of the
  // deviation d = q(t) - q_ref at each node. q(t) sums the Bernstein basis of the quintic, whose
  // sum is 1 within 2 (m + 1) eps, times c = 30 deg; d = 0.5 deg keeps that absolute error, so its
  // relative error is 2 (m + 1) eps |c| / |d| (60 |c| / |d|: about 1.6e-13), twice that squared.
  const double d_rel = 2 * (5 + 1) * std::numeric_limits<double>::epsilon() * c[2] / (0.5 * kRadPerDeg);
  EXPECT_NEAR(evaluateCostTerms(p, x.data()).gamma2, expected, d_rel * expected);
  p.norm = NormKind::Squared;
  EXPECT_NEAR(evaluateCostTerms(p, x.data()).gamma2, expected * expected, 2 * d_rel * expected * expected);
  // M1: weight 1 on position (m), 1/sin(pi/360) on attitude (rad), as the paper's [E3 O3; O3 E3/sin].
  EXPECT_EQ(p.M1.head<3>(), Eigen::Vector3d::Ones());
  EXPECT_NEAR(p.M1[3], 114.59301348013, 1e-9);
}

TEST(Cost, CvodeQuadratureAgreesWithGaussLegendre) {
  const auto f = BezierFormulation::general(deg({5, -10, 10, 20, -10, -20}), deg({-10, -20, 0, 0, 0, -40}), 8);
  PlanningProblem p(robot(), f, 20.0);
  std::mt19937 rng(9);
  const Eigen::VectorXd x = f.straightLineDecision() + test::randomVector(rng, f.decisionSize(), -0.2, 0.2);
  p.integrator.kind = IntegratorKind::Rk4;
  p.integrator.steps = 200;
  p.quadrature.panels = 40;
  const CostTerms<double> gl = evaluateCostTerms(p, x.data());
  p.integrator.kind = IntegratorKind::CvodeAdams;
  p.integrator.rtol = 1e-11;
  p.integrator.atol = 1e-13;
  const CostTerms<double> cv = evaluateCostTerms(p, x.data());
  // Both paths integrate the same smooth integrands to ~1e-10 relative (CVODE rtol 1e-11 with
  // quadrature error control; RK4 at 200 steps ~1e-11; 3-point Gauss-Legendre on 40 panels
  // ~h^6 |g^(6)|); the paper norm has a kink only at t = 0, where it is zero.
  EXPECT_NEAR(cv.gamma1, gl.gamma1, 1e-8 * gl.gamma1);
  EXPECT_NEAR(cv.gamma2, gl.gamma2, 1e-8 * gl.gamma2);
  EXPECT_LT((cv.final_pose.position - gl.final_pose.position).norm(), 1e-9);
}

TEST(Cost, FitnessSchemes) {
  const auto f = BezierFormulation::paper(deg({0, 30, 30, 20, 50, 30}), deg({10, 0, 60, 10, 30, 20}));
  PlanningProblem p(robot(), f, 20.0);
  p.mode = BaseMode::Fixed;
  p.gamma1_weight = 0;
  FitnessSettings s;
  const Eigen::VectorXd exact = f.straightLineDecision();
  const Fitness at_goal = evaluateFitness(p, s, exact.data());
  EXPECT_NEAR(at_goal.violation, 0.0, 1e-12);
  Eigen::VectorXd off = exact;
  off[0] += 1.0 * kRadPerDeg;
  const Fitness missed = evaluateFitness(p, s, off.data());
  EXPECT_NEAR(missed.violation, s.w_dq * 1.0, 1e-9);  // 1 deg of dq, weight per degree
}

}  // namespace
}  // namespace aerom

// ---- CVODES forward sensitivities ----
#include "aerom/cost/sensitivity.hpp"

namespace aerom {
namespace {

BezierTrajectory<double> curvedTrajectory() {
  const auto f = BezierFormulation::general(deg({5, -10, 10, 20, -10, -20}), deg({-10, -20, 0, 0, 0, -40}), 7);
  std::mt19937 rng(17);
  const Eigen::VectorXd x = f.straightLineDecision() + test::randomVector(rng, f.decisionSize(), -0.2, 0.2);
  return BezierTrajectory<double>(f.controlPoints(x.data()), 20.0);
}

SensitivityRequest tightRequest(SensitivityRequest::Wrt wrt) {
  SensitivityRequest r;
  r.wrt = wrt;
  r.cvode.rtol = 1e-12;
  r.cvode.atol = 1e-14;
  r.cvode.max_steps = 1000000;
  return r;
}

// Final position and rotation vector through RK4 (fixed steps, a smooth map of its inputs).
template <typename S>
Eigen::Matrix<S, 6, 1> finalPoseRk4(const RobotModelTpl<S>& m, const BezierTrajectory<S>& c, int steps) {
  BaseTwistSignal<S> sig(m, c, BaseMode::Free);
  const BasePose<S> x = integrateFixedStep<S>(sig, BasePose<S>{}, IntegratorKind::Rk4, steps).back();
  Eigen::Matrix<S, 6, 1> out;
  out.template head<3>() = x.position;
  out.template tail<3>() = logSO3<S>(Mat3<S>(x.attitude.normalized().toRotationMatrix()));
  return out;
}

TEST(Sensitivity, ControlPointsMatchAutodiffThroughRk4) {
  const BezierTrajectory<double> c = curvedTrajectory();
  const SensitivityResult s = cvodesSensitivities(robot(), c, tightRequest(SensitivityRequest::Wrt::ControlPoints));
  ASSERT_EQ(s.jacobian.rows(), 7);
  ASSERT_EQ(s.jacobian.cols(), 6 * 8);
  // Jets through RK4 with 2000 steps (discretization error ~1e-14 relative) for four control
  // points of different joints and positions along the curve.
  using Jet = ceres::Jet<double, 4>;
  const int picks[4][2] = {{0, 3}, {2, 4}, {4, 5}, {5, 2}};
  Eigen::Matrix<Jet, Eigen::Dynamic, Eigen::Dynamic> P = c.controlPoints().cast<Jet>();
  for (int k = 0; k < 4; ++k) P(picks[k][0], picks[k][1]).v[k] = 1.0;
  const RobotModelTpl<Jet> mj = robot().cast<Jet>();
  const auto out = finalPoseRk4<Jet>(mj, BezierTrajectory<Jet>(P, 20.0), 2000);
  for (int r = 0; r < 6; ++r) {
    const double row = s.jacobian.row(r).cwiseAbs().maxCoeff();
    for (int k = 0; k < 4; ++k) {
      const int col = picks[k][0] * 8 + picks[k][1];
      // CVODES at rtol 1e-12 with sensitivity error control: ~1e-9 of the row scale.
      EXPECT_NEAR(s.jacobian(r, col), out[r].v[k], 1e-8 * row) << s.outputs[r] << " / " << s.parameters[col];
    }
  }
  // Values agree with the plain solve.
  EXPECT_LT((sensitivityOutputs(robot(), c, tightRequest(SensitivityRequest::Wrt::ControlPoints)) - s.values)
                .cwiseAbs()
                .maxCoeff(),
            1e-10);
}

TEST(Sensitivity, InertiaMatchesDifferencesOfAFixedStepMap) {
  // Richardson-extrapolated central differences of the RK4 map (no adaptive-step noise) against
  // CVODES: agreement ~1e-8 of each row's scale.
  const BezierTrajectory<double> c = curvedTrajectory();
  const SensitivityResult s = cvodesSensitivities(robot(), c, tightRequest(SensitivityRequest::Wrt::Inertia));
  ASSERT_EQ(s.jacobian.cols(), 4 * 7);
  for (int p : {0, 5, 9, 14, 19, 27}) {
    const int body = p / 4, k = p % 4;
    const BodyInertia<double>& b = body == 0 ? robot().base : robot().links[body - 1];
    const double h = 1e-3 * (k == 0 ? b.mass : principalMoments(b.inertia)[k - 1]);
    auto at = [&](double d) { return finalPoseRk4<double>(perturbedModel(robot(), p, d), c, 1000); };
    const Eigen::Matrix<double, 6, 1> d1 = (at(h) - at(-h)) / (2 * h), d2 = (at(h / 2) - at(-h / 2)) / h;
    const Eigen::Matrix<double, 6, 1> fd = (4 * d2 - d1) / 3;
    for (int r = 0; r < 6; ++r) {
      const double row = s.jacobian.row(r).cwiseAbs().maxCoeff();
      EXPECT_NEAR(s.jacobian(r, p), fd[r], 1e-7 * row) << s.outputs[r] << " / " << s.parameters[p];
    }
  }
}


// An autodiff functor that uses the CVODES cost function inside: the sum of the final position
// coordinates. Its Jacobian must be the sum of the position rows of the sensitivity matrix.
struct SumOfFinalPosition {
  explicit SumOfFinalPosition(ceres::CostFunction* f) : inner(f) {}
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T out[7];
    if (!inner(x, out)) return false;
    r[0] = out[0] + out[1] + out[2];
    return true;
  }
  ceres::DynamicCostFunctionToFunctor inner;
};

TEST(Sensitivity, UsableInsideAutodiffFunctors) {
  const BezierTrajectory<double> c = curvedTrajectory();
  const SensitivityRequest req = tightRequest(SensitivityRequest::Wrt::ControlPoints);
  auto* functor = new SumOfFinalPosition(new BasePoseSensitivityCost(robot(), c.degree(), 20.0, req));
  ceres::DynamicAutoDiffCostFunction<SumOfFinalPosition, 4> cf(functor);
  const int np = 6 * (c.degree() + 1);
  cf.AddParameterBlock(np);
  cf.SetNumResiduals(1);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P = c.controlPoints();
  const double* params[] = {P.data()};
  double r;
  Eigen::VectorXd J(np);
  double* jac[] = {J.data()};
  ASSERT_TRUE(cf.Evaluate(params, &r, jac));
  const SensitivityResult s = cvodesSensitivities(robot(), c, req);
  EXPECT_NEAR(r, s.values.head<3>().sum(), 1e-15);
  const Eigen::VectorXd expected = s.jacobian.topRows<3>().colwise().sum().transpose();
  EXPECT_LT((J - expected).cwiseAbs().maxCoeff(), 1e-14 * expected.cwiseAbs().maxCoeff() + 1e-300);
}

}  // namespace
}  // namespace aerom

namespace aerom {
namespace {

TEST(JointTorques, PowerEqualsTheRateOfKineticEnergy) {
  // No force but the motors' does work (zero external wrench on a free base; a still mount on a
  // fixed one): tau . qdot = dK/dt, with K summed independently of the Newton-Euler sums.
  const RobotModel model = test::paperRobot();
  std::mt19937 rng(11);
  for (BaseMode mode : {BaseMode::Free, BaseMode::Fixed}) {
    for (int k = 0; k < 20; ++k) {
      const VecX<double> q = test::randomVector(rng, 6, -2, 2), qd = test::randomVector(rng, 6, -1, 1),
                         qdd = test::randomVector(rng, 6, -1, 1);
      const JointTorques t = jointTorques(model, q, qd, qdd, mode);
      const double scale = (t.tau.array() * qd.array()).abs().sum();
      EXPECT_NEAR(t.power, t.kinetic_energy_rate, 1e-12 * scale) << "mode " << static_cast<int>(mode);
      EXPECT_GT(t.kinetic_energy, 0);
      // A free base: the total momentum stays zero, so does its rate.
      if (mode == BaseMode::Free) {
        EXPECT_LT(t.momentum_rate.norm(), 1e-12 * model.totalMass() * qdd.norm() + 1e-12);
      }
    }
  }
}

TEST(JointTorques, OneJointOnAFixedBaseIsTheInertiaAboutItsAxis) {
  // Joint 1 alone turning a rigid arm on a fixed base: tau_1 = qddot_1 sum_i (k . I_i k + m_i d_i^2),
  // d_i the distance of CoM i from the axis; the other joints hold what the arm's rotation asks.
  const RobotModel model = test::paperRobot();
  const VecX<double> q = test::deg({5, -10, 10, 20, -10, -20});
  VecX<double> qd = VecX<double>::Zero(6), qdd = VecX<double>::Zero(6);
  qdd[0] = 0.7;
  KinematicsData d(model);
  forwardKinematics(model, d, q);
  const Vec3<double> k = d.axis.col(0), p = d.joint_origin.col(0);
  double J_axis = 0;
  for (int i = 1; i <= 6; ++i) {
    const Vec3<double> r = d.com.col(i) - p;
    J_axis += k.dot(d.inertia[i] * k) + model.links[i - 1].mass * (r - r.dot(k) * k).squaredNorm();
  }
  const JointTorques t = jointTorques(model, q, qd, qdd, BaseMode::Fixed);
  EXPECT_NEAR(t.tau[0], J_axis * qdd[0], 1e-14 * J_axis);
  EXPECT_THROW(jointTorques(model, q.head(5), qd, qdd), std::invalid_argument);
}

TEST(JointTorques, AFixedBaseArmCarriesItsWeight) {
  // Gravity on a fixed base. At rest each motor holds the weight beyond it, the moment about its
  // axis: tau_j = -k_j . sum_{i >= j} (rho_i - p_j) x m_i g (from the body placements alone). In
  // motion the motors' power is the rate of the kinetic plus the potential energy,
  // V = -sum m_i g . rho_i, both from a dual number in time. And the Jets' partials carry the
  // weight's dependence on q (central differences, as in the test below). A free base refuses a
  // gravity: it would fall freely, and its torques are the paper's.
  const RobotModel model = test::paperRobot();
  const Vec3<double> g(0.3, -0.4, -9.80665);
  const VecX<double> q = test::deg({5, -10, 10, 20, -10, -20}), zero = VecX<double>::Zero(6);
  KinematicsData d(model);
  forwardKinematics(model, d, q);
  const JointTorques still = jointTorques(model, q, zero, zero, BaseMode::Fixed, g);
  double largest = 0;
  for (int j = 0; j < 6; ++j) {
    Vec3<double> moment = Vec3<double>::Zero();
    for (int i = j + 1; i <= 6; ++i)
      moment += (d.com.col(i) - d.joint_origin.col(j)).cross(Vec3<double>(-model.links[i - 1].mass * g));
    const double expected = d.axis.col(j).dot(moment);
    largest = std::max(largest, std::abs(expected));
    EXPECT_NEAR(still.tau[j], expected, 1e-13 * (std::abs(expected) + 1)) << "joint " << j + 1;
  }
  EXPECT_GT(largest, 1.0);  // the weight is felt (N m)
  std::mt19937 rng(17);
  for (int k = 0; k < 20; ++k) {
    const VecX<double> qk = test::randomVector(rng, 6, -2, 2), qd = test::randomVector(rng, 6, -1, 1),
                       qdd = test::randomVector(rng, 6, -1, 1);
    const JointTorques t = jointTorques(model, qk, qd, qdd, BaseMode::Fixed, g);
    const double scale = (t.tau.array() * qd.array()).abs().sum();
    EXPECT_NEAR(t.power, t.kinetic_energy_rate + t.potential_energy_rate, 1e-12 * scale);
    EXPECT_GT(std::abs(t.potential_energy_rate), 1e-3 * scale);  // the weight does work here
  }
  const VecX<double> qd = test::randomVector(rng, 6, -1, 1), qdd = test::randomVector(rng, 6, -1, 1);
  const JointTorqueJacobians jac = jointTorqueJacobians(model, q, qd, qdd, BaseMode::Fixed, g);
  const double h = 1e-5;
  const double scale = jac.tau_q.cwiseAbs().maxCoeff();
  for (int j = 0; j < 6; ++j) {
    VecX<double> qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    const VecX<double> fd = (jointTorques(model, qp, qd, qdd, BaseMode::Fixed, g).tau -
                             jointTorques(model, qm, qd, qdd, BaseMode::Fixed, g).tau) / (2 * h);
    EXPECT_LT((jac.tau_q.col(j) - fd).cwiseAbs().maxCoeff(), 1e-8 * scale) << "column " << j;
  }
  EXPECT_THROW(jointTorques(model, q, zero, zero, BaseMode::Free, g), std::invalid_argument);
  EXPECT_THROW(jointTorqueJacobians(model, q, zero, zero, BaseMode::Free, g), std::invalid_argument);
  EXPECT_THROW(jointTorques(model, q, zero, zero, BaseMode::Fixed, Vec3<double>(0, 0, NAN)), std::invalid_argument);
  // Without gravity nothing changes: the default is the paper's model.
  EXPECT_EQ(jointTorques(model, q, qd, qdd, BaseMode::Fixed).tau,
            jointTorques(model, q, qd, qdd, BaseMode::Fixed, Vec3<double>::Zero()).tau);
}

TEST(JointTorques, JacobiansAreTheDerivativesOfTheTorques) {
  // Forward-mode Jets through the closed-form rates against central differences of jointTorques
  // (h = 1e-5: truncation h^2 times the third derivative, rounding eps |tau| / h, both below 1e-8
  // of the largest entry here); and tau_qddot is the reduced inertia, symmetric positive definite.
  const RobotModel model = test::paperRobot();
  std::mt19937 rng(5);
  for (BaseMode mode : {BaseMode::Free, BaseMode::Fixed}) {
    const VecX<double> q = test::randomVector(rng, 6, -2, 2), qd = test::randomVector(rng, 6, -1, 1),
                       qdd = test::randomVector(rng, 6, -1, 1);
    const JointTorqueJacobians jac = jointTorqueJacobians(model, q, qd, qdd, mode);
    // The same code on Jets: the values agree to rounding (Jet arithmetic orders some sums differently).
    const VecX<double> tau = jointTorques(model, q, qd, qdd, mode).tau;
    EXPECT_LT((jac.tau - tau).cwiseAbs().maxCoeff(), 1e-14 * tau.cwiseAbs().maxCoeff());
    const double h = 1e-5;
    for (int which = 0; which < 3; ++which) {
      const Eigen::MatrixXd& J = which == 0 ? jac.tau_q : which == 1 ? jac.tau_qdot : jac.tau_qddot;
      const double scale = J.cwiseAbs().maxCoeff();
      for (int j = 0; j < 6; ++j) {
        VecX<double> a[3] = {q, qd, qdd}, b[3] = {q, qd, qdd};
        a[which][j] += h;
        b[which][j] -= h;
        const VecX<double> fd = (jointTorques(model, a[0], a[1], a[2], mode).tau - jointTorques(model, b[0], b[1], b[2], mode).tau) / (2 * h);
        for (int i = 0; i < 6; ++i) EXPECT_NEAR(J(i, j), fd[i], 1e-8 * scale) << "d tau_" << i + 1 << " / d(" << which << ")_" << j + 1;
      }
    }
    EXPECT_LT((jac.tau_qddot - jac.tau_qddot.transpose()).cwiseAbs().maxCoeff(), 1e-14 * jac.tau_qddot.cwiseAbs().maxCoeff());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(jac.tau_qddot).eigenvalues().minCoeff(), 0.0);
  }
}

TEST(JointTorques, RangesAreTheExtremaOfDenseSamples) {
  // torqueRanges (8 samples, then Brent) against 1 ms sampling of the same motion: never below a
  // dense sample, and above the dense extremum by at most the dense grid's own error (half a
  // spacing squared times the curvature: below 1e-6 of the peak here).
  const RobotModel model = test::paperRobot();
  Eigen::MatrixXd P(6, 8);
  std::mt19937 rng(3);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 8; ++j) P(i, j) = std::uniform_real_distribution<double>(-1, 1)(rng);
  const BezierTrajectory<double> c(P, 4.0);
  const double t0 = 0.5, t1 = 3.2;
  const std::vector<TorqueRange> r = torqueRanges(model, c, BaseMode::Free, t0, t1, 8);
  std::vector<double> lo(6, HUGE_VAL), hi(6, -HUGE_VAL);
  VecX<double> q(6), qd(6), qdd(6);
  for (int k = 0; k <= 2700; ++k) {
    c.evaluate(t0 + k * 1e-3, &q, &qd, &qdd);
    const VecX<double> tau = jointTorques(model, q, qd, qdd).tau;
    for (int i = 0; i < 6; ++i) lo[i] = std::min(lo[i], tau[i]), hi[i] = std::max(hi[i], tau[i]);
  }
  for (int i = 0; i < 6; ++i) {
    const double scale = std::max(std::abs(lo[i]), std::abs(hi[i]));
    EXPECT_GE(r[i].hi, hi[i] - 1e-15 * scale) << "joint " << i + 1;
    EXPECT_LE(r[i].hi, hi[i] + 1e-6 * scale) << "joint " << i + 1;
    EXPECT_LE(r[i].lo, lo[i] + 1e-15 * scale) << "joint " << i + 1;
    EXPECT_GE(r[i].lo, lo[i] - 1e-6 * scale) << "joint " << i + 1;
    EXPECT_GE(r[i].t_hi, t0);
    EXPECT_LE(r[i].t_hi, t1);
  }
  EXPECT_THROW(torqueRanges(model, c, BaseMode::Free, 3.0, 2.0, 8), std::invalid_argument);
  EXPECT_THROW(torqueRanges(model, c, BaseMode::Free, 0.0, 1.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace aerom

#include "aerom/cost/sampled_minimum.hpp"

namespace aerom {
namespace {

TEST(SampledMinimum, PolishesEveryLocalMinimumOfTheSamplesNotOnlyTheSmallest) {
  // A broad dip at 0.3 (depth 0.5) and a deeper, narrower one at 0.77 (depth 0.8, width 0.04)
  // that the samples every 0.1 see only through the sample at 0.8 (0.543, above 0.3's 0.5). The
  // least polished minimum is the narrow dip's (0.198 at 0.76995: the broad dip's tail lowers and
  // shifts it); the broad dip is visited too. Against a scan every 1e-5: never above it by more
  // than Brent's placement costs (t to 1.5e-8: f'' dt^2 / 2 = 1e-13 with f'' = 1000 here), never
  // below it by more than the scan's own miss (f'' (5e-6)^2 / 2 = 1.25e-8).
  const auto f = [](double t) {
    return 1.0 - 0.5 * std::exp(-std::pow((t - 0.3) / 0.2, 2)) - 0.8 * std::exp(-std::pow((t - 0.77) / 0.04, 2));
  };
  std::vector<double> times, values;
  for (int k = 0; k <= 10; ++k) {
    times.push_back(0.1 * k);
    values.push_back(f(times.back()));
  }
  ASSERT_LT(values[3], values[8]);  // the smallest sample is the broad dip's
  std::vector<std::pair<double, double>> visited;
  polishSampledMinima(times.data(), values.data(), 0, 10, 100, f, [](int) { return true; },
                      [&](double t, double v) { visited.emplace_back(t, v); });
  ASSERT_EQ(visited.size(), 2u);  // the samples at 0.3 and 0.8, in order
  EXPECT_NEAR(visited[0].first, 0.3, 1e-6);
  EXPECT_NEAR(visited[1].first, 0.77, 1e-4);
  const double least = std::min(visited[0].second, visited[1].second);
  double dense = HUGE_VAL;
  for (int k = 0; k <= 100000; ++k) dense = std::min(dense, f(1e-5 * k));
  EXPECT_LE(least, dense + 1e-12);
  EXPECT_GE(least, dense - 1.25e-8);
  EXPECT_LT(least, 0.2);
  // Asked to polish only where a sample is within reach (here: below 0.52), the narrow dip is
  // left out: what the callers do with minima far from their bounds.
  visited.clear();
  polishSampledMinima(times.data(), values.data(), 0, 10, 100, f, [&](int k) { return values[k] < 0.52; },
                      [&](double t, double v) { visited.emplace_back(t, v); });
  ASSERT_EQ(visited.size(), 1u);
  EXPECT_NEAR(visited[0].first, 0.3, 1e-6);
  // Within a sub-interval [0.6, 0.8] (samples 0.947, 0.953, 0.543) both edge samples are minima
  // (their inside neighbour is higher): 0.6 stays itself (f rises from it), and the bracket of
  // 0.8, clipped to [0.7, 0.8], holds the narrow dip.
  visited.clear();
  polishSampledMinima(times.data(), values.data(), 6, 8, 100, f, [](int) { return true; },
                      [&](double t, double v) { visited.emplace_back(t, v); });
  ASSERT_EQ(visited.size(), 2u);
  EXPECT_EQ(visited[0].first, 0.6000000000000001);
  EXPECT_EQ(visited[0].second, values[6]);
  EXPECT_LE(visited[1].second, dense + 1e-12);
  EXPECT_GE(visited[1].second, dense - 1.25e-8);
}

}  // namespace
}  // namespace aerom
