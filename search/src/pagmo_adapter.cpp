// pagmo2 baselines behind the aerom search interface (compiled when pagmo is found).
#include <algorithm>
#include <stdexcept>

#include "aerom/search.hpp"
#include "engine.hpp"

#ifdef AEROM_HAVE_PAGMO
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/pso_gen.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#endif

namespace aerom {

#ifdef AEROM_HAVE_PAGMO
namespace {

// Thrown through pagmo's evolve() from the fitness callback when a stopping rule fires (pagmo
// does not catch it; runPagmo does).
struct StopSearch {};

// pagmo copies the problem, so it holds the shared state by pointer. Every point pagmo asks for is
// evaluated by aerom's Tracker (the built-in algorithms' one: it counts, keeps the best and the
// top-k archive, ranks a failed evaluation last). Each of these algorithms evaluates `population`
// points per generation after the initial population, so every population-th evaluation ends a
// generation: the Tracker records it and applies the shared stopping rules, as for the built-in
// algorithms.
struct PagmoProblem {
  struct State {
    search_detail::Tracker* tracker = nullptr;
    int population = 0, generations = 0, generation = 0;
    std::vector<Score> current;  // the scores of the generation being evaluated

    // Counts one evaluated point; at the end of a generation records it and applies the
    // stopping rules (true: stop).
    bool counted(const Score& s) {
      current.push_back(s);
      if (tracker->evaluations() > population && static_cast<int>(current.size()) == population) {
        ++generation;
        const bool stop = tracker->endIteration(generation, current, generations);
        current.clear();
        return stop && generation < generations;
      }
      if (tracker->evaluations() == population) current.clear();  // the initial population: no generation yet
      return false;
    }
  };
  State* state = nullptr;
  const SearchBounds* bounds = nullptr;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    State& st = *state;
    const Score s = st.tracker->evaluate({Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()))})[0];
    if (st.counted(s)) throw StopSearch{};
    return {st.tracker->order().key(s)};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(bounds->lower.data(), bounds->lower.data() + bounds->lower.size()),
            pagmo::vector_double(bounds->upper.data(), bounds->upper.data() + bounds->upper.size())};
  }
};

// pagmo's batch fitness evaluation (a user-defined bfe) through the Tracker, which evaluates the
// batch on its thread pool (common.threads) and returns the scores by index: deterministic
// whatever the thread count. pso_gen evaluates each generation's swarm in one call.
struct TrackerBatchEvaluator {
  pagmo::vector_double operator()(const pagmo::problem& prob, const pagmo::vector_double& dvs) const {
    PagmoProblem::State& st = *prob.extract<PagmoProblem>()->state;
    const size_t dim = prob.get_nx(), count = dvs.size() / dim;
    std::vector<Eigen::VectorXd> x(count);
    for (size_t i = 0; i < count; ++i)
      x[i] = Eigen::Map<const Eigen::VectorXd>(dvs.data() + i * dim, static_cast<Eigen::Index>(dim));
    const std::vector<Score> scores = st.tracker->evaluate(x);
    pagmo::vector_double out(count);
    bool stop = false;
    for (size_t i = 0; i < count; ++i) {
      stop = st.counted(scores[i]) || stop;
      out[i] = st.tracker->order().key(scores[i]);
    }
    if (stop) throw StopSearch{};
    return out;
  }
  std::string get_name() const { return "aerom Tracker batch evaluation"; }
};

// The one pagmo algorithm of these with batch evaluation (a pagmo bfe) in pagmo 2.18.
bool evaluatesInBatches(const std::string& name) { return name == "pso-gen"; }

// The named algorithm with aerom's settings for the whole budget. Verbosity 0: pagmo prints
// nothing (its log goes to std::cout, which is process-wide), so nothing has to be silenced and
// concurrent pagmo searches do not wait for each other; the log is the Tracker's.
pagmo::algorithm makeAlgorithm(const std::string& name, unsigned gens, unsigned seed) {
  if (name == "pso") return pagmo::algorithm(pagmo::pso(gens, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed));
  if (name == "pso-gen") {
    // The generational PSO: the same coefficients, the swarm evaluated as one batch (on
    // common.threads, through TrackerBatchEvaluator).
    pagmo::pso_gen a(gens, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed);
    a.set_bfe(pagmo::bfe(TrackerBatchEvaluator{}));
    return pagmo::algorithm(a);
  }
  if (name == "sga") return pagmo::algorithm(pagmo::sga(gens, 0.9, 15.0, 0.02, 20.0, 2u, "sbx", "polynomial", "tournament", seed));
  if (name == "de") return pagmo::algorithm(pagmo::de(gens, 0.8, 0.9, 2u, 1e-30, 1e-30, seed));
  if (name == "sade") return pagmo::algorithm(pagmo::sade(gens, 2u, 1u, 1e-30, 1e-30, false, seed));
  if (name == "cmaes") return pagmo::algorithm(pagmo::cmaes(gens, -1, -1, -1, -1, 0.5, 1e-30, 1e-30, false, true, seed));
  throw std::invalid_argument("unknown pagmo algorithm '" + name + "' (pso, pso-gen, sga, de, sade, cmaes)");
}

}  // namespace

bool pagmoAvailable() { return true; }

SearchResult runPagmo(const Objective& f, const SearchBounds& bounds, const PagmoOptions& o) {
  bounds.validate();
  const SearchCommon& common = o.common;
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const int population = o.population;
  const unsigned gens = static_cast<unsigned>(std::max<long>(1, (o.evaluations - population) / population));
  const unsigned seed = static_cast<unsigned>(common.seed);
  pagmo::algorithm algo = makeAlgorithm(o.algorithm, gens, seed);
  search_detail::Tracker tracker(f, bounds, common);
  const bool batches = evaluatesInBatches(o.algorithm);
  if (common.threads > 1 && !batches)
    tracker.warnings.push_back("pagmo-" + o.algorithm + " evaluates one point at a time (pagmo 2.18 has no batch " +
                               "evaluation for it; pagmo-pso-gen has): search.threads = " + std::to_string(common.threads) + " is not used");
  PagmoProblem::State state{&tracker, population, static_cast<int>(gens), 0, {}};
  pagmo::problem prob(PagmoProblem{&state, &bounds});
  const auto size = static_cast<pagmo::population::size_type>(population);
  pagmo::population pop = batches ? pagmo::population(prob, pagmo::bfe(TrackerBatchEvaluator{}), size, seed)
                                  : pagmo::population(prob, size, seed);
  for (size_t i = 0; i < o.initial.size() && i < pop.size(); ++i) {
    if (o.initial[i].size() != bounds.dimension()) throw std::invalid_argument("pagmo: an initial point has the wrong size");
    const Eigen::VectorXd x = o.initial[i].cwiseMax(bounds.lower).cwiseMin(bounds.upper);
    pop.set_x(i, pagmo::vector_double(x.data(), x.data() + x.size()));
  }
  try {
    pop = algo.evolve(pop);
  } catch (const StopSearch&) {
    // A stopping rule fired: the Tracker has the reason, the best and the log.
  }
  return tracker.finish();
}

#else
bool pagmoAvailable() { return false; }
SearchResult runPagmo(const Objective&, const SearchBounds&, const PagmoOptions&) {
  throw std::runtime_error("aerom was built without pagmo2 (Debian libpagmo-dev); rerun scripts/setup.sh");
}
#endif

}  // namespace aerom
