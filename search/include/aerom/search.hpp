// aerom/search.hpp: global search over a box, HPSO (paper Section 4) and baselines.
//
// HPSO, per iteration k = 1..N, for each particle i (Eq. 29):
//     v_i <- w_i v_i + c1_i r1 (xb_i - x_i) + c2_i r2 (xg - x_i),   x_i <- x_i + v_i,
// r1, r2 ~ U[0,1] per coordinate, with the self-adaptive coefficients (Eq. 30-32), corrected as in
// docs/search.md (iteration k instead of the particle index i; |x0 - xf| in the exponent so every
// coefficient moves monotonically from its initial value x0 to its final value xf):
//     x(k) = (x0 - xf) exp(-|x0 - xf| / g_i * k / N) + xf,     g_i = ||xg - xb_i||  (g_i = 0 -> x = xf).
// HpsoOptions::paper_literal keeps the printed form, exponent -(x0 - xf)/g_i * i/N, for comparison only
// (its c2 diverges to -infinity for small g_i: c20 < c2f makes the exponent positive).
// Then the GA step: each particle joins crossover with probability pc (the chosen ones are paired
// at random; SBX with eta_c, or arithmetic), and mutation with probability pm (Gaussian with
// sigma = mutation_scale * range, or polynomial with eta_m, on each coordinate with probability
// 1/D, at least one). Bounds: positions clamped (or reflected) into the box, the offending
// velocity component set to zero; velocities clamped to velocity_clamp * range.
// Stop: best <= epsilon, or best unchanged (relative change <= stall_tolerance) for more than
// k_max consecutive iterations, or N iterations, or the evaluation budget.
//
// Determinism: every particle owns a random stream seeded from (seed, particle index); the swarm
// is evaluated in parallel batches whose results are stored by particle index, so the result is
// bit-identical for any thread count with the same seed.
//
// Constraints: an Objective returns a Score {value, violation}. ConstraintHandling::Penalty ranks
// by value + violation (the caller has already weighted the violation); FeasibilityRules ranks a
// feasible score (violation <= feasibility_tolerance) above any infeasible one, feasible ones by
// value, infeasible ones by violation (Deb 2000).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <limits>
#include <memory>
#include <type_traits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace aerom {

struct Score {
  double value = 0;
  double violation = 0;
};

enum class ConstraintHandling { Penalty, FeasibilityRules };

struct ScoreOrder {
  ConstraintHandling handling = ConstraintHandling::Penalty;
  double feasibility_tolerance = 1e-9;
  /// True if a ranks strictly before b.
  bool better(const Score& a, const Score& b) const;
  /// The scalar the stopping test and the history use.
  double key(const Score& s) const;
};

/// The function to minimize: thread-safe, called concurrently with distinct thread indices.
using Objective = std::function<Score(const double* x, int thread)>;

struct SearchBounds {
  Eigen::VectorXd lower, upper;
  int dimension() const { return static_cast<int>(lower.size()); }
  void validate() const;  // sizes, finite, lower < upper; throws std::invalid_argument
};

enum class StopReason { Epsilon, Stalled, MaxIterations, MaxEvaluations };
std::string stopReasonName(StopReason r);

struct IterationRecord {
  int iteration = 0;
  double best = 0;       // key of the best score so far
  double mean = 0;       // mean key of the current swarm
  double diversity = 0;  // mean distance of the particles to their centroid, relative to the box diagonal
  long evaluations = 0;  // cumulative
  // The best score's parts (best = order.key of them): its objective and its violation (the
  // weighted penalty).
  double best_objective = std::numeric_limits<double>::quiet_NaN();
  double best_violation = std::numeric_limits<double>::quiet_NaN();
};

struct Candidate {
  Eigen::VectorXd x;
  Score score;
};

struct SearchResult {
  Candidate best;
  int iterations = 0;
  StopReason reason = StopReason::MaxIterations;
  long evaluations = 0;
  std::vector<IterationRecord> history;
  std::vector<Candidate> top;          // best distinct candidates (personal bests), best first
  std::vector<std::string> warnings;   // e.g. coefficients outside the stability region of Eq. (33)
};

/// Options shared by every algorithm of this header.
/// The most threads a search (and the refine's starts) may use.
constexpr int kMaxSearchThreads = 1024;

struct SearchCommon {
  std::uint64_t seed = 1;
  int threads = 1;
  long max_evaluations = 0;            // 0 = no limit beyond the iteration count
  double epsilon = -std::numeric_limits<double>::infinity();  // stop when best key <= epsilon
  int k_max = 100;                     // stop when unchanged for more than k_max iterations
  double stall_tolerance = 1e-12;      // "unchanged": relative change of the best key <= this
  int top_k = 5;                       // distinct candidates returned
  double distinct_distance = 1e-6;     // relative to the box diagonal
  ScoreOrder order;
  std::function<void(const IterationRecord&)> progress;  // called after every iteration (optional)
  /// Each check in one place (as Ceres' options): false with the reason ("search.FIELD: ...").
  bool IsValid(std::string* error) const;
};

struct HpsoOptions {
  SearchCommon common;
  int particles = 30;
  int iterations = 300;                // N
  double w0 = 0.9, wf = 0.1;
  double c10 = 2.0, c1f = 0.1;
  double c20 = 0.1, c2f = 2.0;
  double pc = 0.75, pm = 0.15;
  bool paper_literal = false;
  enum class Crossover { Sbx, Arithmetic } crossover = Crossover::Sbx;
  double sbx_eta = 15.0;
  enum class Mutation { Gaussian, Polynomial } mutation = Mutation::Gaussian;
  double mutation_scale = 0.1;         // Gaussian sigma as a fraction of the range
  double polynomial_eta = 20.0;
  enum class BoundHandling { Clamp, Reflect } bounds = BoundHandling::Clamp;
  double velocity_clamp = 0.5;         // |v_d| <= velocity_clamp * range_d
  /// Initial positions (optional): the first rows seed the swarm, the rest is uniform in the box.
  std::vector<Eigen::VectorXd> initial;
  bool IsValid(std::string* error) const;
};

/// Coefficient x(k) of Eq. (30)-(32) for particle index i (paper_literal only), iteration k of N,
/// distance g. See the header comment for both forms.
double hpsoCoefficient(double x0, double xf, double g, int k, int N, int i, bool paper_literal);

/// Eq. (33) with r1 = r2 = 1 (the worst case): w < 1, c1 + c2 > 0, 4w - 4(c1 + c2) + 4 > 0.
bool insideStabilityRegion(double w, double c1, double c2);

SearchResult runHpso(const Objective& f, const SearchBounds& bounds, const HpsoOptions& options);

// ---- Baselines behind the same interface ----

struct PsoOptions {
  SearchCommon common;
  int particles = 30;
  int iterations = 300;
  enum class Inertia { Constant, LinearDecreasing, Constriction } inertia = Inertia::Constriction;
  double w = 0.7298, w_start = 0.9, w_end = 0.4;  // Constant uses w; LinearDecreasing w_start -> w_end
  double c1 = 1.49618, c2 = 1.49618;              // Constriction: Clerc & Kennedy chi = 0.7298, c = 2.05 chi
  double velocity_clamp = 0.5;
  std::vector<Eigen::VectorXd> initial;
  bool IsValid(std::string* error) const;
};
SearchResult runPso(const Objective& f, const SearchBounds& bounds, const PsoOptions& options);

struct GaOptions {
  SearchCommon common;
  int population = 30;
  int generations = 300;
  double crossover_probability = 0.9;  // SBX
  double sbx_eta = 15.0;
  double mutation_eta = 20.0;          // polynomial, per coordinate with probability 1/D
  int tournament = 2;
  int elites = 2;
  std::vector<Eigen::VectorXd> initial;
  bool IsValid(std::string* error) const;
};
SearchResult runGa(const Objective& f, const SearchBounds& bounds, const GaOptions& options);

/// pagmo2 algorithms on the same problem (pso, pso-gen, sga, de, sade, cmaes), generations from the
/// evaluation budget; `initial` points replace the first members of pagmo's random population.
/// Every point is evaluated through the shared tracker: one history record per generation and the
/// shared stopping rules between generations (SearchCommon), pagmo silent (verbosity 0, no lock).
/// pso-gen (pagmo's generational PSO, pso's coefficients) evaluates each swarm as one batch
/// through a pagmo bfe on common.threads; the others evaluate one point at a time (pagmo 2.18 has
/// no batch evaluation for them) and warn when common.threads > 1. Throws std::runtime_error if aerom was built without pagmo.
struct PagmoOptions {
  SearchCommon common;
  std::string algorithm = "cmaes";     // pso | pso-gen | sga | de | sade | cmaes
  int population = 30;                 // >= 7 (de and sade need it)
  long evaluations = 9000;             // budget: generations = (evaluations - population) / population
  std::vector<Eigen::VectorXd> initial;
  bool IsValid(std::string* error) const;
};
SearchResult runPagmo(const Objective& f, const SearchBounds& bounds, const PagmoOptions& options);
bool pagmoAvailable();

// ---- One interface for every algorithm (as pagmo::algorithm) ----

/// A search algorithm as a value: any type `A` with
///     SearchResult run(const Objective&, const SearchBounds&, const std::vector<Eigen::VectorXd>& initial) const;
///     std::string name() const;
///     SearchCommon& common();
/// (Hpso, Pso, Ga, Pagmo below). `initial` points seed the population before the options' own.
class SearchAlgorithm {
 public:
  template <typename A, typename = std::enable_if_t<!std::is_same_v<std::decay_t<A>, SearchAlgorithm>>>
  SearchAlgorithm(A algorithm) : self_(std::make_shared<Model<A>>(std::move(algorithm))) {}

  SearchResult run(const Objective& f, const SearchBounds& bounds,
                   const std::vector<Eigen::VectorXd>& initial = {}) const {
    return self_->run(f, bounds, initial);
  }
  std::string name() const { return self_->name(); }
  /// Seed, threads, stopping rules, constraint handling and progress of the algorithm (copy on write).
  SearchCommon& common() {
    if (self_.use_count() > 1) self_ = self_->clone();
    return self_->common();
  }
  const SearchCommon& common() const { return self_->common(); }
  /// The wrapped algorithm, or null if it is not an A.
  template <typename A>
  const A* extract() const {
    const auto* m = dynamic_cast<const Model<A>*>(self_.get());
    return m ? &m->a : nullptr;
  }

 private:
  struct Concept {
    virtual ~Concept() = default;
    virtual SearchResult run(const Objective&, const SearchBounds&, const std::vector<Eigen::VectorXd>&) const = 0;
    virtual std::string name() const = 0;
    virtual SearchCommon& common() = 0;
    virtual std::shared_ptr<Concept> clone() const = 0;
  };
  template <typename A>
  struct Model final : Concept {
    explicit Model(A algorithm) : a(std::move(algorithm)) {}
    SearchResult run(const Objective& f, const SearchBounds& b, const std::vector<Eigen::VectorXd>& x0) const override {
      return a.run(f, b, x0);
    }
    std::string name() const override { return a.name(); }
    SearchCommon& common() override { return a.common(); }
    std::shared_ptr<Concept> clone() const override { return std::make_shared<Model<A>>(a); }
    A a;
  };
  std::shared_ptr<Concept> self_;
};

inline std::string algorithmLabel(const HpsoOptions&) { return "hpso"; }
inline std::string algorithmLabel(const PsoOptions&) { return "pso"; }
inline std::string algorithmLabel(const GaOptions&) { return "ga"; }
inline std::string algorithmLabel(const PagmoOptions& o) { return "pagmo-" + o.algorithm; }

/// The algorithms of this header as SearchAlgorithm models: Hpso{options}, Pso{...}, ...
template <typename Options, SearchResult (*Run)(const Objective&, const SearchBounds&, const Options&)>
struct OptionsAlgorithm {
  Options options;
  SearchResult run(const Objective& f, const SearchBounds& b, const std::vector<Eigen::VectorXd>& x0) const {
    Options o = options;
    o.initial.insert(o.initial.begin(), x0.begin(), x0.end());
    return Run(f, b, o);
  }
  std::string name() const { return algorithmLabel(options); }
  SearchCommon& common() { return options.common; }
};
using Hpso = OptionsAlgorithm<HpsoOptions, &runHpso>;
using Pso = OptionsAlgorithm<PsoOptions, &runPso>;
using Ga = OptionsAlgorithm<GaOptions, &runGa>;
using Pagmo = OptionsAlgorithm<PagmoOptions, &runPagmo>;

// ---- The registry: every algorithm by name, with its own settings and its factory ----

/// A setting of one algorithm beyond the shared ones (population, iterations, SearchCommon):
/// its key (as in case files), its default, and whether it is a boolean (0 or 1).
struct AlgorithmSetting {
  std::string key;
  double default_value = 0;
  bool boolean = false;
};
using AlgorithmSettings = std::map<std::string, double>;  // key -> value, booleans 0 or 1

/// One registered algorithm. `make` builds it from the shared settings, a population
/// (particles) of `population` and an evaluation budget of population * (iterations + 1) (HPSO,
/// PSO and GA run `iterations` iterations; pagmo's generations follow from the budget), and its
/// own settings (missing keys take their defaults); it validates the options (IsValid) and throws
/// std::invalid_argument with the reason ("search.FIELD: ...").
struct SearchAlgorithmEntry {
  std::string name;
  std::vector<AlgorithmSetting> settings;
  std::function<SearchAlgorithm(const SearchCommon&, int population, int iterations, const AlgorithmSettings&)> make;
};

/// The registry, in a fixed order: hpso (with its coefficients w0, wf, c10, c1f, c20, c2f, pc, pm
/// and paper_literal), pso, ga, and pagmo-pso, pagmo-pso-gen, pagmo-sga, pagmo-de, pagmo-sade, pagmo-cmaes where
/// aerom was built with pagmo2 (their entries exist either way; running one without it throws).
const std::vector<SearchAlgorithmEntry>& searchAlgorithms();
/// The entry of `name`; throws std::invalid_argument naming the registered names.
const SearchAlgorithmEntry& searchAlgorithm(const std::string& name);
/// The registered names, in the registry's order.
const std::vector<std::string>& searchAlgorithmNames();
/// searchAlgorithm(name).make(common, population, iterations, {}): every own setting at its default.
SearchAlgorithm searchAlgorithmFromName(const std::string& name, const SearchCommon& common, int population,
                                        int iterations);

// ---- Test functions for benchmarks (minimum 0) ----
struct TestFunction {
  std::string name;
  double lower, upper;  // the usual box, per coordinate
  std::function<double(const double*, int)> f;
};
TestFunction testFunction(const std::string& name);  // sphere|rosenbrock|rastrigin|ackley|griewank|schwefel

}  // namespace aerom
