// `aerom search-bench`: the search algorithms on standard test functions, over several seeds.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "aerom/search.hpp"
#include "commands.hpp"

namespace aerom::app {
namespace {

struct BenchArgs {
  std::string function = "rastrigin";
  int dim = 10;
  long evals = 9000;
  std::vector<std::string> algorithms = {"hpso"};
  int seeds = 25;
  int threads = 1;
  bool json = false;
};

SearchResult runOne(const std::string& algo, const Objective& f, const SearchBounds& b, long evals,
                    std::uint64_t seed, int threads) {
  SearchCommon common;
  common.seed = seed;
  common.threads = threads;
  common.max_evaluations = evals;
  const int pop = 30;
  const int iters = static_cast<int>(std::max<long>(1, evals / pop - 1));
  common.k_max = iters;  // spend the whole budget: the table compares final errors at equal cost
  if (algo == "hpso") {
    HpsoOptions o;
    o.common = common;
    o.particles = pop;
    o.iterations = iters;
    return runHpso(f, b, o);
  }
  if (algo == "pso" || algo == "pso-constant" || algo == "pso-linear") {
    PsoOptions o;
    o.common = common;
    o.particles = pop;
    o.iterations = iters;
    if (algo == "pso-constant") {
      o.inertia = PsoOptions::Inertia::Constant;
      o.w = 0.7;
      o.c1 = o.c2 = 1.5;
    } else if (algo == "pso-linear") {
      o.inertia = PsoOptions::Inertia::LinearDecreasing;
      o.c1 = o.c2 = 2.0;
    }
    return runPso(f, b, o);
  }
  if (algo == "ga") {
    GaOptions o;
    o.common = common;
    o.population = pop;
    o.generations = static_cast<int>(std::max<long>(1, (evals - pop) / (pop - o.elites)));
    return runGa(f, b, o);
  }
  if (algo.rfind("pagmo-", 0) == 0) {
    PagmoOptions o;
    o.common = common;
    o.algorithm = algo.substr(6);
    o.population = pop;
    o.evaluations = evals;
    return runPagmo(f, b, o);
  }
  throw std::invalid_argument("--algorithm: unknown '" + algo + "'");
}

void bench(const BenchArgs& a) {
  if (a.dim < 1) throw std::invalid_argument("--dim: must be >= 1");
  if (a.seeds < 1) throw std::invalid_argument("--seeds: must be >= 1");
  const TestFunction tf = testFunction(a.function);
  SearchBounds b{Eigen::VectorXd::Constant(a.dim, tf.lower), Eigen::VectorXd::Constant(a.dim, tf.upper)};
  const int dim = a.dim;
  const Objective f = [&tf, dim](const double* x, int) { return Score{tf.f(x, dim), 0.0}; };
  nlohmann::json out = nlohmann::json::array();
  if (!a.json)
    std::printf("%-13s %-11s %4s %7s %5s %12s %12s %12s %12s\n", "algorithm", "function", "dim", "evals", "seeds",
                "median", "min", "max", "evals/s");
  for (const auto& algo : a.algorithms) {
    std::vector<double> err;
    long total = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < a.seeds; ++s) {
      const SearchResult r = runOne(algo, f, b, a.evals, 1000 + s, a.threads);
      err.push_back(r.best.score.value);
      total += r.evaluations;
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<double> sorted = err;
    std::sort(sorted.begin(), sorted.end());
    const size_t m = sorted.size();
    const double median = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
    const double rate = total / secs;
    if (a.json)
      out.push_back({{"algorithm", algo}, {"function", a.function}, {"dim", a.dim}, {"evals", a.evals},
                     {"seeds", a.seeds}, {"threads", a.threads}, {"median", median}, {"min", sorted.front()},
                     {"max", sorted.back()}, {"evaluations_per_second", rate}, {"errors", err}});
    else
      std::printf("%-13s %-11s %4d %7ld %5d %12.4e %12.4e %12.4e %12.4g\n", algo.c_str(), a.function.c_str(), a.dim,
                  a.evals, a.seeds, median, sorted.front(), sorted.back(), rate);
  }
  if (a.json) std::cout << out.dump(2) << "\n";
}

}  // namespace

void registerSearchBenchCommand(CLI::App& app) {
  static BenchArgs a;
  auto* c = app.add_subcommand("search-bench", "Search algorithms on standard test functions (final error over seeds)");
  c->add_option("--function", a.function, "sphere | rosenbrock | rastrigin | ackley | griewank | schwefel")
      ->check(CLI::IsMember({"sphere", "rosenbrock", "rastrigin", "ackley", "griewank", "schwefel"}));
  c->add_option("--dim", a.dim, "dimension");
  c->add_option("--evals", a.evals, "evaluation budget per run");
  // The registry's names, and the two PSO inertia variants this benchmark adds after pso.
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const std::string& n : searchAlgorithmNames()) {
      out.push_back(n);
      if (n == "pso") out.insert(out.end(), {"pso-constant", "pso-linear"});
    }
    return out;
  }();
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : " | ") + n;
  c->add_option("--algorithm", a.algorithms,
                list + " (repeatable; pso: Clerc constriction, pso-constant and pso-linear: inertia weights)")
      ->check(CLI::IsMember(names));
  c->add_option("--seeds", a.seeds, "runs (seeds 1000, 1001, ...)");
  c->add_option("--threads", a.threads, "evaluation threads")->check(CLI::PositiveNumber);
  c->add_flag("--json", a.json, "print JSON instead of a table");
  c->callback([] { bench(a); });
}

}  // namespace aerom::app
