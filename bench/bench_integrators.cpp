// Cost of the base twist map and of one base-pose integration over the paper's case 2 motion.
//   build/bench/bench_integrators [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include "aerom/integrators.hpp"
#include "aerom/kinematics.hpp"

namespace {

using namespace aerom;

const RobotModel& robot() {
  static const RobotModel m = loadRobotUrdfFile(std::string(AEROM_SOURCE_DIR) + "/examples/robots/zhao2022_aerom.urdf").model;
  return m;
}

BezierTrajectory<double> case2() {
  Eigen::VectorXd q0(6), qf(6);
  q0 << 5, -10, 10, 20, -10, -20;
  qf << -10, -20, 0, 0, 0, -40;
  const auto f = BezierFormulation::paper(q0 * M_PI / 180, qf * M_PI / 180);
  const Eigen::VectorXd x = f.straightLineDecision();
  return BezierTrajectory<double>(f.controlPoints(x.data()), 20.0);
}

void BM_BaseTwist(benchmark::State& state) {
  const RobotModel& m = robot();
  KinematicsData d(m);
  VecX<double> q = VecX<double>::LinSpaced(6, 0.1, 0.6), qd = VecX<double>::LinSpaced(6, -0.1, 0.1);
  for (auto _ : state) {
    q[0] += 1e-9;
    benchmark::DoNotOptimize(baseTwist(m, d, q, qd));
  }
}
BENCHMARK(BM_BaseTwist);

void BM_ForwardKinematics(benchmark::State& state) {
  const RobotModel& m = robot();
  KinematicsData d(m);
  VecX<double> q = VecX<double>::LinSpaced(6, 0.1, 0.6);
  for (auto _ : state) {
    q[0] += 1e-9;
    forwardKinematics(m, d, q);
    benchmark::DoNotOptimize(d.system_com);
  }
}
BENCHMARK(BM_ForwardKinematics);

// One trajectory integration to the final pose, at the settings that reach 1e-10 on this motion
// (scripts/integrator_study.py): arg = rtol exponent for CVODE, steps for the fixed-step methods.
void BM_Integrate(benchmark::State& state, IntegratorKind kind, bool fixed_point = false) {
  const RobotModel& m = robot();
  const BezierTrajectory<double> c = case2();
  IntegratorSettings s;
  s.kind = kind;
  s.cvode_fixed_point = fixed_point;
  if (kind == IntegratorKind::CvodeAdams || kind == IntegratorKind::CvodeBdf) {
    s.rtol = std::pow(10.0, -static_cast<double>(state.range(0)));
    s.atol = s.rtol * 1e-2;
  } else {
    s.steps = static_cast<int>(state.range(0));
  }
  long evals = 0;
  for (auto _ : state) {
    const BasePoseSolution sol = integrateBasePose(m, c, BaseMode::Free, {}, s, {0.0, 20.0});
    evals = sol.stats.twist_evaluations;
    benchmark::DoNotOptimize(sol.pose.back().position);
  }
  state.counters["twist_evals"] = static_cast<double>(evals);
}
BENCHMARK_CAPTURE(BM_Integrate, cvode_adams, IntegratorKind::CvodeAdams)->Arg(9)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Integrate, cvode_adams_fixed_point, IntegratorKind::CvodeAdams, true)->Arg(9)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Integrate, cvode_bdf, IntegratorKind::CvodeBdf)->Arg(9)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Integrate, rk4, IntegratorKind::Rk4)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Integrate, lie, IntegratorKind::LieRkmk4)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Integrate, magnus4, IntegratorKind::Magnus4)->Arg(25)->Arg(50)->Arg(100)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Integrate, magnus6, IntegratorKind::Magnus6)->Arg(12)->Arg(16)->Arg(25)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
