// Search throughput: evaluations per second of HPSO on the planner's fitness (paper case 2, paper
// formulation, RK4 path) with 1 and 2 evaluation threads; the ratio is the thread speedup.
//   build/bench/bench_search
#include <benchmark/benchmark.h>

#include "aerom/cost.hpp"
#include "aerom/kinematics.hpp"
#include "aerom/search.hpp"

namespace {

using namespace aerom;

void BM_HpsoCase2Fitness(benchmark::State& state) {
  static const RobotModel m =
      loadRobotUrdfFile(std::string(AEROM_SOURCE_DIR) + "/examples/robots/zhao2022_aerom.urdf").model;
  Eigen::VectorXd q0(6), qf(6);
  q0 << 5, -10, 10, 20, -10, -20;
  qf << -10, -20, 0, 0, 0, -40;
  PlanningProblem p(m, BezierFormulation::paper(q0 * M_PI / 180, qf * M_PI / 180), 20.0);
  const FitnessSettings fs;
  const Objective f = [&](const double* x, int) {
    const Fitness v = evaluateFitness(p, fs, x);
    return Score{v.objective, v.violation};
  };
  SearchBounds b{qf.array() * M_PI / 180 - 0.2, qf.array() * M_PI / 180 + 0.2};
  HpsoOptions o;
  o.iterations = 20;
  o.common.k_max = 1000;
  o.common.threads = static_cast<int>(state.range(0));
  long evals = 0;
  for (auto _ : state) evals += runHpso(f, b, o).evaluations;
  state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(evals), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HpsoCase2Fitness)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HpsoSphere(benchmark::State& state) {
  const Objective f = [](const double* x, int) {
    double s = 0;
    for (int i = 0; i < 10; ++i) s += x[i] * x[i];
    return Score{s, 0};
  };
  SearchBounds b{Eigen::VectorXd::Constant(10, -5.12), Eigen::VectorXd::Constant(10, 5.12)};
  HpsoOptions o;
  o.common.threads = static_cast<int>(state.range(0));
  long evals = 0;
  for (auto _ : state) evals += runHpso(f, b, o).evaluations;
  state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(evals), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HpsoSphere)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
