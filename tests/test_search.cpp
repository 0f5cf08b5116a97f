// Tests of aerom::search: HPSO schedules, the paper-literal defect, stopping, determinism, bounds.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/search.hpp"
#include "aerom/search/parallel.hpp"

namespace aerom {
namespace {

SearchBounds box(int D, double lo, double hi) {
  return SearchBounds{Eigen::VectorXd::Constant(D, lo), Eigen::VectorXd::Constant(D, hi)};
}

Objective sphere(int D) {
  return [D](const double* x, int) {
    double s = 0;
    for (int i = 0; i < D; ++i) s += x[i] * x[i];
    return Score{s, 0};
  };
}

TEST(HpsoSchedule, CorrectedCoefficientsMoveMonotonicallyBetweenTheirEndValues) {
  const HpsoOptions o;
  const std::vector<std::pair<double, double>> params = {{o.w0, o.wf}, {o.c10, o.c1f}, {o.c20, o.c2f}};
  for (auto [x0, xf] : params) {
    for (double g : {1e-6, 0.01, 0.3, 1.0, 10.0, 1e3}) {
      double prev = x0;
      for (int k = 0; k <= o.iterations; ++k) {
        const double c = hpsoCoefficient(x0, xf, g, k, o.iterations, 7, false);
        // (x0 - xf) e + xf rounds within one ulp of the end values.
        EXPECT_GE(c, std::min(x0, xf) - 1e-15);
        EXPECT_LE(c, std::max(x0, xf) + 1e-15);
        if (x0 > xf) EXPECT_LE(c, prev); else EXPECT_GE(c, prev);
        prev = c;
      }
      EXPECT_NEAR(hpsoCoefficient(x0, xf, g, 0, o.iterations, 0, false), x0, 1e-15);
    }
    // g = 0 (the particle that holds the global best): the final value, no division by zero.
    EXPECT_EQ(hpsoCoefficient(x0, xf, 0.0, 5, o.iterations, 0, false), xf);
  }
  // Smaller g moves faster (the paper's Fig. 3 intent).
  EXPECT_LT(hpsoCoefficient(0.9, 0.1, 0.1, 30, 300, 0, false), hpsoCoefficient(0.9, 0.1, 1.0, 30, 300, 0, false));
}

TEST(HpsoSchedule, PaperLiteralC2LeavesItsRange) {
  // As printed, c20 = 0.1 < c2f = 2.0 makes the exponent positive: c2 = -1.9 e^{1.9 i/(g N)} + 2
  // goes below c20 for any i > 0 and diverges to -infinity as g -> 0.
  const HpsoOptions o;
  const double c2 = hpsoCoefficient(o.c20, o.c2f, 0.01, 0, o.iterations, 29, true);
  EXPECT_LT(c2, std::min(o.c20, o.c2f));
  EXPECT_LT(hpsoCoefficient(o.c20, o.c2f, 1e-3, 0, o.iterations, 29, true), -1e30);
  // w and c1 (x0 > xf) stay in range even as printed.
  const double w = hpsoCoefficient(o.w0, o.wf, 0.01, 0, o.iterations, 29, true);
  EXPECT_GE(w, o.wf);
  EXPECT_LE(w, o.w0);
}

TEST(HpsoSchedule, StabilityRegionOfEquation33) {
  EXPECT_TRUE(insideStabilityRegion(0.5, 0.5, 0.5));
  EXPECT_FALSE(insideStabilityRegion(1.0, 0.5, 0.5));      // w < 1
  EXPECT_FALSE(insideStabilityRegion(0.9, 2.0, 0.1));      // the paper's initial values: 4w - 4 phi + 4 < 0
  EXPECT_FALSE(insideStabilityRegion(0.5, -0.5, 0.2));     // phi > 0
}

TEST(Hpso, WarnsWhenCoefficientsLeaveTheStabilityRegion) {
  HpsoOptions o;
  o.iterations = 3;
  const SearchResult r = runHpso(sphere(4), box(4, -1, 1), o);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("Eq. (33)"), std::string::npos);
  o.w0 = o.wf = 0.5;
  o.c10 = o.c1f = o.c20 = o.c2f = 0.5;
  EXPECT_TRUE(runHpso(sphere(4), box(4, -1, 1), o).warnings.empty());
}

TEST(Hpso, SolvesSphere10dWithinThePaperBudget) {
  const HpsoOptions o;  // 30 particles, N = 300, paper coefficients
  const SearchResult r = runHpso(sphere(10), box(10, -5.12, 5.12), o);
  EXPECT_LT(r.best.score.value, 1e-6);
  EXPECT_LE(r.evaluations, 30L * 301);
}

TEST(Hpso, StopsAfterKmaxOnAFlatFunction) {
  HpsoOptions o;
  o.common.k_max = 100;
  const Objective flat = [](const double*, int) { return Score{1.0, 0}; };
  const SearchResult r = runHpso(flat, box(3, -1, 1), o);
  EXPECT_EQ(r.reason, StopReason::Stalled);
  EXPECT_EQ(r.iterations, 101);  // k_eq = 101 > 100 = k_max, as in the paper's case studies
}

TEST(Hpso, StopsAtEpsilon) {
  HpsoOptions o;
  o.common.epsilon = 1e-2;
  const SearchResult r = runHpso(sphere(2), box(2, -1, 1), o);
  EXPECT_EQ(r.reason, StopReason::Epsilon);
  EXPECT_LE(r.best.score.value, 1e-2);
  EXPECT_LT(r.iterations, 300);
}

TEST(Hpso, BitIdenticalForAnyThreadCount) {
  auto run = [](int threads) {
    HpsoOptions o;
    o.iterations = 60;
    o.common.threads = threads;
    o.common.seed = 42;
    const Objective rastrigin = [](const double* x, int) {
      double s = 50;
      for (int i = 0; i < 5; ++i) s += x[i] * x[i] - 10 * std::cos(2 * M_PI * x[i]);
      return Score{s, 0};
    };
    return runHpso(rastrigin, box(5, -5.12, 5.12), o);
  };
  const SearchResult a = run(1), b = run(2);
  ASSERT_EQ(a.best.x.size(), b.best.x.size());
  EXPECT_EQ(std::memcmp(a.best.x.data(), b.best.x.data(), sizeof(double) * a.best.x.size()), 0);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (size_t k = 0; k < a.history.size(); ++k) {
    EXPECT_EQ(a.history[k].best, b.history[k].best);
    EXPECT_EQ(a.history[k].mean, b.history[k].mean);
    EXPECT_EQ(a.history[k].diversity, b.history[k].diversity);
  }
}

TEST(Search, BoundsAreNeverViolated) {
  const SearchBounds b{(Eigen::VectorXd(3) << -1, 0, 2).finished(), (Eigen::VectorXd(3) << 1, 0.5, 2.1).finished()};
  std::atomic<int> outside{0};
  // Minimum far outside the box pulls every particle onto the bounds.
  const Objective f = [&](const double* x, int) {
    for (int d = 0; d < 3; ++d)
      if (x[d] < b.lower[d] || x[d] > b.upper[d]) ++outside;
    return Score{std::pow(x[0] - 10, 2) + std::pow(x[1] + 10, 2) + std::pow(x[2] - 10, 2), 0};
  };
  HpsoOptions h;
  h.iterations = 50;
  h.common.threads = 2;
  runHpso(f, b, h);
  h.bounds = HpsoOptions::BoundHandling::Reflect;
  h.mutation = HpsoOptions::Mutation::Polynomial;
  h.crossover = HpsoOptions::Crossover::Arithmetic;
  runHpso(f, b, h);
  PsoOptions p;
  p.iterations = 50;
  runPso(f, b, p);
  GaOptions g;
  g.generations = 50;
  runGa(f, b, g);
  EXPECT_EQ(outside.load(), 0);
}

TEST(Search, FeasibilityRulesPreferFeasiblePoints) {
  ScoreOrder o;
  o.handling = ConstraintHandling::FeasibilityRules;
  EXPECT_TRUE(o.better(Score{100, 0}, Score{1, 1e-3}));    // feasible beats infeasible
  EXPECT_TRUE(o.better(Score{1, 0}, Score{2, 0}));          // feasible: by value
  EXPECT_TRUE(o.better(Score{100, 1e-4}, Score{1, 1e-3}));  // infeasible: by violation
  ScoreOrder pen;
  EXPECT_TRUE(pen.better(Score{1, 0.5}, Score{2, 0}));      // penalty: value + violation
}

TEST(Search, TopCandidatesAreDistinctAndSorted) {
  HpsoOptions o;
  o.iterations = 50;
  o.common.top_k = 4;
  const SearchResult r = runHpso(sphere(3), box(3, -1, 1), o);
  ASSERT_GE(r.top.size(), 2u);
  EXPECT_EQ(r.top.front().score.value, r.best.score.value);
  for (size_t i = 1; i < r.top.size(); ++i) {
    EXPECT_LE(r.top[i - 1].score.value, r.top[i].score.value);
    for (size_t j = 0; j < i; ++j) EXPECT_GT((r.top[i].x - r.top[j].x).norm(), 0.0);
  }
}

TEST(Search, BaselinesSolveSphere) {
  PsoOptions p;
  EXPECT_LT(runPso(sphere(5), box(5, -5, 5), p).best.score.value, 1e-6);
  GaOptions g;
  EXPECT_LT(runGa(sphere(5), box(5, -5, 5), g).best.score.value, 1e-2);
  if (pagmoAvailable()) {
    PagmoOptions c;
    c.evaluations = 6000;
    const SearchResult r = runPagmo(sphere(5), box(5, -5, 5), c);
    EXPECT_LT(r.best.score.value, 1e-6);
    // One log record per generation, evaluations increasing.
    ASSERT_GT(r.history.size(), 100u);
    for (size_t k = 1; k < r.history.size(); ++k) EXPECT_GT(r.history[k].evaluations, r.history[k - 1].evaluations);
    c.algorithm = "nope";
    EXPECT_THROW(runPagmo(sphere(5), box(5, -5, 5), c), std::invalid_argument);
  }
}

TEST(Search, PagmoKeepsTheSharedLogAndStoppingRulesWithoutALock) {
  // Every pagmo algorithm: one record per generation of `population` evaluations, the shared
  // stopping rules (epsilon here) applied between generations, the top-k archive, and two
  // concurrent runs giving the bits of a lone one (pagmo prints nothing, so nothing is locked).
  if (!pagmoAvailable()) GTEST_SKIP() << "built without pagmo";
  for (const std::string name : {"pso", "pso-gen", "sga", "de", "sade", "cmaes"}) {
    PagmoOptions o;
    o.algorithm = name;
    o.population = 30;
    o.evaluations = 30 + 30 * 40;
    o.common.k_max = 1000000;
    const SearchResult r = runPagmo(sphere(4), box(4, -5, 5), o);
    EXPECT_EQ(r.reason, StopReason::MaxIterations) << name;
    EXPECT_EQ(r.iterations, 40) << name;
    ASSERT_EQ(r.history.size(), 40u) << name;
    for (int k = 0; k < 40; ++k) EXPECT_EQ(r.history[k].evaluations, 30L * (k + 2)) << name << " generation " << k + 1;
    EXPECT_EQ(r.evaluations, 30L * 41) << name;
    ASSERT_FALSE(r.top.empty()) << name;
    EXPECT_EQ(r.top.front().score.value, r.best.score.value) << name;
    EXPECT_EQ(r.history.back().best, r.best.score.value) << name;

    PagmoOptions e = o;
    e.common.epsilon = 1e300;  // met by the first generation's best
    const SearchResult re = runPagmo(sphere(4), box(4, -5, 5), e);
    EXPECT_EQ(re.reason, StopReason::Epsilon) << name;
    EXPECT_EQ(re.iterations, 1) << name;
    EXPECT_EQ(re.evaluations, 60L) << name;

    SearchResult a, b;
    std::thread ta([&] { a = runPagmo(sphere(4), box(4, -5, 5), o); });
    std::thread tb([&] { b = runPagmo(sphere(4), box(4, -5, 5), o); });
    ta.join();
    tb.join();
    EXPECT_EQ(a.best.x, r.best.x) << name;
    EXPECT_EQ(b.best.x, r.best.x) << name;
  }
  PagmoOptions t;
  t.common.threads = 2;
  t.evaluations = 300;
  const SearchResult rt = runPagmo(sphere(3), box(3, -1, 1), t);
  ASSERT_EQ(rt.warnings.size(), 1u);
  EXPECT_NE(rt.warnings[0].find("search.threads = 2 is not used"), std::string::npos) << rt.warnings[0];
}

TEST(Search, PagmoPsoGenUsesTheThreadsWithTheSameBits) {
  // pagmo's pso_gen hands each swarm to the tracker as one batch (a pagmo bfe): evaluated on the
  // shared threads, scores by index, so two threads give one thread's bits, and no warning.
  if (!pagmoAvailable()) GTEST_SKIP() << "built without pagmo";
  PagmoOptions o;
  o.algorithm = "pso-gen";
  o.population = 20;
  o.evaluations = 20 * 31;
  o.common.k_max = 1000000;
  std::atomic<int> concurrent{0}, most{0};
  // The objective notes how many evaluations run at once (a batch on two threads overlaps).
  const Objective plain = sphere(4);
  const Objective f = [&](const double* x, int thread) {
    const int now = ++concurrent;
    int seen = most.load();
    while (now > seen && !most.compare_exchange_weak(seen, now)) {
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    --concurrent;
    return plain(x, thread);
  };
  const SearchResult one = runPagmo(f, box(4, -5, 5), o);
  EXPECT_EQ(most.load(), 1);
  o.common.threads = 2;
  most = 0;
  const SearchResult two = runPagmo(f, box(4, -5, 5), o);
  EXPECT_EQ(most.load(), 2);
  EXPECT_TRUE(two.warnings.empty());
  EXPECT_EQ(one.best.x, two.best.x);
  EXPECT_EQ(one.evaluations, two.evaluations);
  ASSERT_EQ(one.history.size(), two.history.size());
  for (size_t k = 0; k < one.history.size(); ++k) EXPECT_EQ(one.history[k].best, two.history[k].best) << k;
  // It optimizes: the swarm's best after 30 generations is below the first generation's.
  EXPECT_LT(two.history.back().best, two.history.front().best);
}

TEST(Search, EveryAlgorithmRunsBehindOneInterface) {
  // The type-erased SearchAlgorithm: each name gives an algorithm that solves a sphere within its
  // budget, seeded with the initial point, and copies share nothing mutable.
  SearchCommon common;
  common.seed = 3;
  for (const std::string& name : searchAlgorithmNames()) {
    if (name.rfind("pagmo-", 0) == 0 && !pagmoAvailable()) continue;
    SearchAlgorithm a = searchAlgorithmFromName(name, common, 20, 150);
    EXPECT_EQ(a.name(), name);
    const Eigen::VectorXd start = Eigen::VectorXd::Constant(3, 0.5);
    const SearchResult r = a.run(sphere(3), box(3, -5, 5), {start});
    EXPECT_LT(r.best.score.value, 0.25) << name;  // at least as good as the seeded start (0.75)
    EXPECT_FALSE(r.history.empty()) << name;
    SearchAlgorithm b = a;
    b.common().seed = 99;
    EXPECT_EQ(a.common().seed, 3u) << "a copy must not change the original";
  }
  EXPECT_THROW(searchAlgorithmFromName("annealing", common, 20, 10), std::invalid_argument);
  EXPECT_NE(searchAlgorithmFromName("hpso", common, 20, 10).extract<Hpso>(), nullptr);
  EXPECT_EQ(searchAlgorithmFromName("hpso", common, 20, 10).extract<Pso>(), nullptr);
}

TEST(ThreadPool, AnExceptionInAWorkerReachesTheCallerLowestIndexFirst) {
  // Every index runs (the pool drains), then the error of the lowest failing index is rethrown,
  // for any thread count; before, a worker's exception terminated the program.
  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    std::atomic<int> ran{0};
    try {
      pool.parallelFor(40, [&](int i, int) {
        ++ran;
        if (i == 7 || i == 23) throw std::runtime_error("index " + std::to_string(i));
      });
      ADD_FAILURE() << "no exception with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 7");
    }
    EXPECT_EQ(ran.load(), 40);
    // The pool stays usable.
    std::atomic<int> again{0};
    pool.parallelFor(5, [&](int, int) { ++again; });
    EXPECT_EQ(again.load(), 5);
  }
}

TEST(ThreadPool, EveryIndexRunsOnceInBatchesBackToBackOrAfterAPause) {
  // Batches that follow at once may find a worker not yet back in its wait (it has reported the
  // last batch done); batches after a pause find it asleep on the condition variable. A lost
  // wake-up hangs here (ctest's timeout); an index run twice or not at all fails the counts.
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    for (int batch = 0; batch < 300; ++batch) {
      if (batch % 60 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      const int n = batch % 9;
      std::vector<std::atomic<int>> hits(n);
      std::atomic<bool> thread_in_range{true};
      pool.parallelFor(n, [&](int i, int thread) {
        ++hits[i];
        if (thread < 0 || thread >= threads) thread_in_range = false;
      });
      for (int i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << "batch " << batch << ", index " << i;
      ASSERT_TRUE(thread_in_range.load());
    }
  }  // destroyed right after a batch
  ThreadPool idle(2);
  std::this_thread::sleep_for(std::chrono::milliseconds(2));  // destroyed while its worker sleeps
}

TEST(Hpso, AnObjectiveThatThrowsOnAWorkerThreadIsAnError) {
  HpsoOptions o;
  o.common.threads = 2;
  o.particles = 8;
  o.iterations = 3;
  const SearchBounds b{Eigen::VectorXd::Constant(2, -1), Eigen::VectorXd::Constant(2, 1)};
  EXPECT_THROW(runHpso([](const double*, int) -> Score { throw std::runtime_error("bad objective"); }, b, o),
               std::runtime_error);
}

}  // namespace
}  // namespace aerom
