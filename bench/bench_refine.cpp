// Cost of the refine's NLP functions with their exact Jacobian, against one plain evaluation, on
// the refine discretizations of the example cases (Magnus6, 12 x 3 quadrature nodes):
//   case3-general: degree 8 (18 variables), refine.steps 36, final-attitude constraint
//   case2-general: degree 12 (42 variables), refine.steps 12
// and the motor torques (cost/dynamics.hpp) on the paper robot: one inverse dynamics, its Jacobians,
// and the refine's torque rows of case2-general at 0.3 N m (case6-torque) with their gradients;
// the collision distances (FCL) of one configuration and the refine's collision rows of
// case5-collision (margin 2 cm, the post) with their gradients, without and with the post, and the
// 1 ms check of a plan's clearance.
//   build/bench/bench_refine [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "../refine/src/collision_windows.hpp"
#include "../refine/src/torque_windows.hpp"
#include "aerom/kinematics.hpp"
#include "aerom/refine.hpp"

namespace {

using namespace aerom;

const RobotModel& robot() {
  static const RobotModel m = loadRobotUrdfFile(std::string(AEROM_SOURCE_DIR) + "/examples/robots/zhao2022_aerom.urdf").model;
  return m;
}

struct Setup {
  PlanningProblem problem;
  RefineOptions options;
  Eigen::VectorXd x;
};

Setup makeCase(bool case3) {
  Eigen::VectorXd q0(6), qf(6);
  if (case3) {
    q0 << -10, 30, 40, 60, 30, 75;
    qf << 10, 20, 50, 75, 45, 90;
  } else {
    q0 << 5, -10, 10, 20, -10, -20;
    qf << -10, -20, 0, 0, 0, -40;
  }
  Setup s{PlanningProblem(robot(), BezierFormulation::general(q0 * kRadPerDeg, qf * kRadPerDeg, case3 ? 8 : 12), 20.0), {}, {}};
  s.problem.integrator.kind = IntegratorKind::Magnus6;
  s.problem.integrator.steps = case3 ? 36 : 12;
  s.problem.quadrature.panels = 12;
  if (case3) {
    s.problem.base_initial.attitude = Eigen::Quaterniond(rotationFromRpy<double>(Vec3<double>(-5, 5, -5) * kRadPerDeg));
    s.problem.base_desired = BasePose<double>();
    s.problem.base_reference = *s.problem.base_desired;
    s.options.constrain_base_attitude = true;
  }
  s.x = s.problem.formulation.straightLineDecision();
  for (int d = 0; d < s.x.size(); ++d) s.x[d] += 0.05 * std::sin(1.7 * d);
  return s;
}

void BM_Plain(benchmark::State& state) {
  const Setup s = makeCase(state.range(0) == 3);
  for (auto _ : state) benchmark::DoNotOptimize(evaluateCostTerms(s.problem, s.x.data()));
}
void BM_JacobianTangent(benchmark::State& state) {
  const Setup s = makeCase(state.range(0) == 3);
  for (auto _ : state)
    benchmark::DoNotOptimize(evaluateRefineFunctions(s.problem, s.options, s.x, RefineDerivatives::Tangent));
}
void BM_JacobianJets(benchmark::State& state) {
  const Setup s = makeCase(state.range(0) == 3);
  for (auto _ : state)
    benchmark::DoNotOptimize(evaluateRefineFunctions(s.problem, s.options, s.x, RefineDerivatives::Jets));
}
// Argument: 3 = the case3-general set-up, 2 = the case2-general set-up.
void BM_JointTorques(benchmark::State& state) {
  const VecX<double> q = VecX<double>::LinSpaced(6, -0.5, 0.7), qd = VecX<double>::LinSpaced(6, 0.2, -0.3),
                     qdd = VecX<double>::LinSpaced(6, -0.1, 0.1);
  for (auto _ : state) benchmark::DoNotOptimize(jointTorques(robot(), q, qd, qdd));
}
void BM_JointTorqueJacobians(benchmark::State& state) {
  const VecX<double> q = VecX<double>::LinSpaced(6, -0.5, 0.7), qd = VecX<double>::LinSpaced(6, 0.2, -0.3),
                     qdd = VecX<double>::LinSpaced(6, -0.1, 0.1);
  for (auto _ : state) benchmark::DoNotOptimize(jointTorqueJacobians(robot(), q, qd, qdd));
}
// One evaluation of a refine row set (values and gradients) at the set-up's x, built anew each
// iteration so that no cache carries over.
template <typename Rows>
void timeRows(benchmark::State& state, const Setup& s) {
  const int windows = limitWindowCount(s.options, s.problem.formulation);
  std::vector<double> g, J;
  const Eigen::VectorXd& x = s.x;
  for (auto _ : state) {
    const Rows rows(s.problem, windows, s.options.limit_tightening);
    g.resize(rows.size());
    J.resize(static_cast<size_t>(rows.size()) * x.size());
    rows.evaluate(x.data(), g.data(), J.data(), static_cast<int>(x.size()));
    benchmark::DoNotOptimize(g.data());
  }
}
void BM_TorqueRows(benchmark::State& state) {
  Setup s = makeCase(false);
  s.problem.limits.qdot_max = Eigen::VectorXd::Constant(6, 10 * kRadPerDeg);
  s.problem.limits.qddot_max = Eigen::VectorXd::Constant(6, 5 * kRadPerDeg);
  s.problem.limits.torque_max = Eigen::VectorXd::Constant(6, 0.3);
  timeRows<detail::TorqueWindows>(state, s);
}
// The torques alone, per time point: 1000 samples of torqueRanges with no polishing (one
// kinematics workspace, no energy), divided by the samples in the report.
void BM_TorqueSamples(benchmark::State& state) {
  const Setup s = makeCase(false);
  const BezierTrajectory<double> traj(s.problem.formulation.controlPoints(s.x.data()), s.problem.T);
  const std::vector<double> never(6, HUGE_VAL);
  for (auto _ : state) benchmark::DoNotOptimize(torqueRanges(robot(), traj, BaseMode::Free, 0.0, s.problem.T, 1000, never));
  state.counters["per_point_us"] = benchmark::Counter(1001.0 * state.iterations(), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
// case5-collision's collision model: the example robot's shapes, and with `post` its obstacle.
std::shared_ptr<const CollisionModel> case5Collision(bool post) {
  const LoadedRobot r = loadRobotUrdfFile(std::string(AEROM_SOURCE_DIR) + "/examples/robots/zhao2022_aerom.urdf");
  std::vector<Obstacle> obstacles;
  if (post) {
    Obstacle o{"post", {}};
    o.shape.kind = BodyShape::Kind::Sphere;
    o.shape.body = -1;
    o.shape.radius = 0.06;
    o.shape.placement.t = Vec3<double>(0.97, -0.044, -1.015);
    obstacles.push_back(o);
  }
  return std::make_shared<const CollisionModel>(robot(), r.collisions, obstacles);
}
// All pairs of one configuration, exactly (no culling), and culled at 6 cm (the refine's reach).
void BM_CollisionDistances(benchmark::State& state) {
  const auto cm = case5Collision(true);
  CollisionData data(robot(), *cm);
  const VecX<double> q = VecX<double>::LinSpaced(6, -0.5, 0.7);
  const double exact_below = state.range(0) ? 0.06 : HUGE_VAL;
  for (auto _ : state) {
    computeDistances(robot(), *cm, data, q, Placement<double>::Identity(), exact_below);
    benchmark::DoNotOptimize(data.pairs.data());
  }
  state.counters["pairs"] = static_cast<double>(cm->pairs().size());
}
void BM_CollisionRows(benchmark::State& state) {
  Setup s = makeCase(false);
  s.problem.collision = case5Collision(state.range(0) == 1);
  timeRows<detail::CollisionWindows>(state, s);
}
// The 1 ms check of a plan (referenceClearance: 20001 samples of every pair over T = 20 s, the base
// pose from CVODE), without and with the post, on case2-general's set-up.
void BM_ReferenceClearance(benchmark::State& state) {
  Setup s = makeCase(false);
  s.problem.collision = case5Collision(state.range(0) == 1);
  for (auto _ : state) benchmark::DoNotOptimize(referenceClearance(s.problem, s.x));
}
BENCHMARK(BM_CollisionDistances)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReferenceClearance)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CollisionRows)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TorqueSamples)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_JointTorques)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_JointTorqueJacobians)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TorqueRows)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Plain)->Arg(3)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_JacobianTangent)->Arg(3)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_JacobianJets)->Arg(3)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
