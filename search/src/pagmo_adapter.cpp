// pagmo2 baselines behind the aerom search interface (compiled when pagmo is found).
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "aerom/search.hpp"

#ifdef AEROM_HAVE_PAGMO
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#endif

namespace aerom {

#ifdef AEROM_HAVE_PAGMO
namespace {

// pagmo copies the problem; the objective is shared by pointer and evaluated on thread 0.
struct PagmoProblem {
  const Objective* f = nullptr;
  const SearchBounds* bounds = nullptr;
  ScoreOrder order;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const { return {order.key((*f)(x.data(), 0))}; }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(bounds->lower.data(), bounds->lower.data() + bounds->lower.size()),
            pagmo::vector_double(bounds->upper.data(), bounds->upper.data() + bounds->upper.size())};
  }
};

}  // namespace

bool pagmoAvailable() { return true; }

// pagmo's per-generation log as aerom's history: every pagmo log line starts with
// (generation, fevals, best).
template <typename Algo>
void appendLog(const pagmo::algorithm& algo, std::vector<IterationRecord>& history) {
  const Algo* a = algo.extract<Algo>();
  if (!a) return;
  for (const auto& line : a->get_log()) {
    IterationRecord r;
    r.iteration = static_cast<int>(std::get<0>(line));
    r.evaluations = static_cast<long>(std::get<1>(line));
    r.best = std::get<2>(line);
    r.mean = r.best;
    history.push_back(r);
  }
}

SearchResult runPagmo(const Objective& f, const SearchBounds& bounds, const PagmoOptions& o) {
  bounds.validate();
  const std::string& name = o.algorithm;
  const SearchCommon& common = o.common;
  const int population = o.population;
  const long evaluations = o.evaluations;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const unsigned gens = static_cast<unsigned>(std::max<long>(1, (evaluations - population) / population));
  const unsigned seed = static_cast<unsigned>(common.seed);
  pagmo::algorithm algo;
  if (name == "pso")
    algo = pagmo::algorithm(pagmo::pso(gens, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed));
  else if (name == "sga")
    algo = pagmo::algorithm(pagmo::sga(gens, 0.9, 15.0, 0.02, 20.0, 2u, "sbx", "polynomial", "tournament", seed));
  else if (name == "de")
    algo = pagmo::algorithm(pagmo::de(gens, 0.8, 0.9, 2u, 1e-30, 1e-30, seed));
  else if (name == "sade")
    algo = pagmo::algorithm(pagmo::sade(gens, 2u, 1u, 1e-30, 1e-30, false, seed));
  else if (name == "cmaes")
    algo = pagmo::algorithm(pagmo::cmaes(gens, -1, -1, -1, -1, 0.5, 1e-30, 1e-30, false, true, seed));
  else
    throw std::invalid_argument("unknown pagmo algorithm '" + name + "' (pso, sga, de, sade, cmaes)");
  algo.set_verbosity(1);
  PagmoProblem udp{&f, &bounds, common.order};
  pagmo::problem prob(udp);
  pagmo::population pop(prob, static_cast<pagmo::population::size_type>(population), seed);
  for (size_t i = 0; i < o.initial.size() && i < pop.size(); ++i) {
    if (o.initial[i].size() != bounds.dimension()) throw std::invalid_argument("pagmo: an initial point has the wrong size");
    const Eigen::VectorXd x = o.initial[i].cwiseMax(bounds.lower).cwiseMin(bounds.upper);
    pop.set_x(i, pagmo::vector_double(x.data(), x.data() + x.size()));
  }
  {
    // With verbosity 1 pagmo keeps its per-generation log and also prints it to std::cout; the
    // print is swallowed (aerom's output is its own). std::cout is process-wide, so the swap is
    // serialized: concurrent pagmo searches in one process run one at a time.
    static std::mutex cout_mutex;
    std::lock_guard<std::mutex> lock(cout_mutex);
    std::ostringstream sink;
    std::streambuf* saved = std::cout.rdbuf(sink.rdbuf());
    try {
      pop = algo.evolve(pop);
    } catch (...) {
      std::cout.rdbuf(saved);
      throw;
    }
    std::cout.rdbuf(saved);
  }
  SearchResult r;
  appendLog<pagmo::pso>(algo, r.history);
  appendLog<pagmo::sga>(algo, r.history);
  appendLog<pagmo::de>(algo, r.history);
  appendLog<pagmo::sade>(algo, r.history);
  appendLog<pagmo::cmaes>(algo, r.history);
  const auto& xb = pop.champion_x();
  r.best.x = Eigen::Map<const Eigen::VectorXd>(xb.data(), static_cast<Eigen::Index>(xb.size()));
  r.best.score = f(xb.data(), 0);
  r.evaluations = static_cast<long>(pop.get_problem().get_fevals());
  r.iterations = static_cast<int>(gens);
  r.reason = StopReason::MaxIterations;
  if (r.history.empty() || r.history.back().iteration != r.iterations) {
    IterationRecord rec;
    rec.iteration = r.iterations;
    rec.best = common.order.key(r.best.score);
    rec.best_objective = r.best.score.value;
    rec.best_violation = r.best.score.violation;
    rec.mean = rec.best;
    rec.evaluations = r.evaluations;
    r.history.push_back(rec);
  }
  if (common.progress)
    for (const auto& h : r.history) common.progress(h);
  r.top.push_back(r.best);
  return r;
}
#else
bool pagmoAvailable() { return false; }
SearchResult runPagmo(const Objective&, const SearchBounds&, const PagmoOptions&) {
  throw std::runtime_error("aerom was built without pagmo2 (Debian libpagmo-dev); rerun scripts/setup.sh");
}
#endif

}  // namespace aerom
