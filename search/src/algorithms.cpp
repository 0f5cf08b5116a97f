// HPSO (paper Section 4) and the PSO / GA baselines.
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "engine.hpp"

namespace aerom {

using search_detail::makeStream;
using search_detail::Tracker;
using search_detail::uniform01;

double hpsoCoefficient(double x0, double xf, double g, int k, int N, int i, bool paper_literal) {
  if (paper_literal) {
    // As printed: exp(-(x0 - xf)/g * i/N), with i the particle index.
    if (g <= 0) {  // exp(-inf) = 0 for x0 > xf; exp(+inf) diverges for x0 < xf
      if (x0 == xf) return xf;
      return x0 > xf ? xf : -std::numeric_limits<double>::infinity();
    }
    return (x0 - xf) * std::exp(-(x0 - xf) / g * static_cast<double>(i) / N) + xf;
  }
  // Corrected: iteration k, |x0 - xf| so the coefficient moves monotonically from x0 to xf; g = 0
  // (the particle holding the global best) takes the final, exploiting value.
  if (g <= 0) return xf;
  return (x0 - xf) * std::exp(-std::abs(x0 - xf) / g * static_cast<double>(k) / N) + xf;
}

bool insideStabilityRegion(double w, double c1, double c2) {
  const double phi = c1 + c2;  // r1 = r2 = 1
  return w < 1 && phi > 0 && 4 * w - 4 * phi + 4 > 0;
}

namespace {

bool failWith(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

template <typename Options>
void checkValid(const Options& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
}

}  // namespace

bool SearchCommon::IsValid(std::string* error) const {
  if (threads < 1 || threads > kMaxSearchThreads)
    return failWith(error, "search.threads: must be in 1.." + std::to_string(kMaxSearchThreads));
  if (k_max < 0) return failWith(error, "search.k_max: must be >= 0");
  if (top_k < 1) return failWith(error, "search.top_k: must be >= 1");
  if (max_evaluations < 0) return failWith(error, "search.max_evaluations: must be >= 0");
  if (!(stall_tolerance >= 0)) return failWith(error, "search.stall_tolerance: must be >= 0");
  if (std::isnan(epsilon)) return failWith(error, "search.epsilon: not a number");
  if (!(order.feasibility_tolerance >= 0)) return failWith(error, "search.feasibility_tolerance: must be >= 0");
  return true;
}

// Swarm sizes are capped at 100000: beyond that a run is a typo, not a study (and would not end).
bool HpsoOptions::IsValid(std::string* error) const {
  if (!common.IsValid(error)) return false;
  if (particles < 2 || particles > 100000) return failWith(error, "search.particles: must be in 2..100000");
  if (iterations < 1) return failWith(error, "search.iterations: must be >= 1");
  if (!(pc >= 0 && pc <= 1)) return failWith(error, "search.pc: must be in [0, 1]");
  if (!(pm >= 0 && pm <= 1)) return failWith(error, "search.pm: must be in [0, 1]");
  for (double c : {w0, wf, c10, c1f, c20, c2f})
    if (!std::isfinite(c)) return failWith(error, "search: the HPSO coefficients must be finite");
  if (!(mutation_scale > 0) || !(velocity_clamp > 0)) return failWith(error, "search: mutation_scale and velocity_clamp must be > 0");
  return true;
}

bool PsoOptions::IsValid(std::string* error) const {
  if (!common.IsValid(error)) return false;
  if (particles < 2 || particles > 100000) return failWith(error, "search.particles: must be in 2..100000");
  if (iterations < 1) return failWith(error, "search.iterations: must be >= 1");
  return true;
}

bool GaOptions::IsValid(std::string* error) const {
  if (!common.IsValid(error)) return false;
  if (population < 4 || population > 100000) return failWith(error, "search.particles: the GA needs a population in 4..100000");
  if (generations < 1) return failWith(error, "search.iterations: must be >= 1");
  if (elites < 0 || elites >= population) return failWith(error, "search: GA elites must be in 0..population-1");
  if (tournament < 1) return failWith(error, "search: GA tournament must be >= 1");
  return true;
}

bool PagmoOptions::IsValid(std::string* error) const {
  if (!common.IsValid(error)) return false;
  if (population < 7 || population > 100000) return failWith(error, "search.particles: pagmo needs a population in 7..100000 (de and sade)");
  // pagmo's sga pairs parents for its sbx crossover (the one aerom uses): an odd population is
  // refused by pagmo at run time, in its own words.
  if (algorithm == "sga" && population % 2 != 0)
    return failWith(error, "search.particles: pagmo-sga (sbx crossover) needs an even population, got " + std::to_string(population));
  if (evaluations < population) return failWith(error, "search: the pagmo evaluation budget is smaller than one population");
  return true;
}

namespace {

std::vector<Eigen::VectorXd> initialSwarm(const SearchBounds& b, int n, const std::vector<Eigen::VectorXd>& seeds,
                                          std::uint64_t seed) {
  std::vector<Eigen::VectorXd> x(n);
  for (int i = 0; i < n; ++i) {
    auto g = makeStream(seed, 1000003ULL + i);
    if (i < static_cast<int>(seeds.size())) {
      if (seeds[i].size() != b.dimension()) throw std::invalid_argument("initial point of the wrong dimension");
      x[i] = seeds[i];
      search_detail::clampToBox(b, x[i], nullptr);
    } else {
      x[i] = search_detail::uniformPoint(b, g);
    }
  }
  return x;
}

// Particle swarm state shared by HPSO and PSO: positions, velocities (initially +-0.1 range),
// personal bests, and one random stream per particle.
struct Swarm {
  Swarm(const SearchBounds& b, int n, const std::vector<Eigen::VectorXd>& seeds, std::uint64_t seed)
      : x(initialSwarm(b, n, seeds, seed)), v(n) {
    const Eigen::VectorXd range = b.upper - b.lower;
    for (int i = 0; i < n; ++i) {
      stream.push_back(makeStream(seed, i));
      v[i].resize(b.dimension());
      for (int d = 0; d < b.dimension(); ++d) v[i][d] = (2 * uniform01(stream[i]) - 1) * 0.1 * range[d];
    }
  }
  /// Eq. (29) for particle i with coefficients (w, c1, c2): r1, r2 from the particle's stream,
  /// velocity clamped to vmax, then the position update and the bound handling.
  void move(int i, double w, double c1, double c2, const Eigen::VectorXd& xg, const Eigen::VectorXd& vmax,
            const SearchBounds& b, bool reflect) {
    auto& g = stream[i];
    for (int d = 0; d < x[i].size(); ++d) {
      const double r1 = uniform01(g), r2 = uniform01(g);
      double vd = w * v[i][d] + c1 * r1 * (pbest[i][d] - x[i][d]) + c2 * r2 * (xg[d] - x[i][d]);
      if (!std::isfinite(vd)) vd = 0;  // paper_literal coefficients can overflow
      v[i][d] = std::clamp(vd, -vmax[d], vmax[d]);
      x[i][d] += v[i][d];
    }
    if (reflect)
      search_detail::reflectIntoBox(b, x[i], &v[i]);
    else
      search_detail::clampToBox(b, x[i], &v[i]);
  }
  /// Evaluates every particle and updates the personal bests.
  void evaluate(Tracker& tr) {
    score = tr.evaluate(x);
    if (pbest.empty()) {
      pbest = x;
      pscore = score;
      return;
    }
    for (size_t i = 0; i < x.size(); ++i)
      if (tr.order().better(score[i], pscore[i])) {
        pbest[i] = x[i];
        pscore[i] = score[i];
      }
  }
  std::vector<Eigen::VectorXd> x, v, pbest;
  std::vector<Score> score, pscore;
  std::vector<std::mt19937_64> stream;
};

// The result, with the stop reason set to the budget when the loop left early for it.
SearchResult finishRun(Tracker& tr, int k, int N) {
  SearchResult r = tr.finish();
  if (k <= N && r.reason == StopReason::MaxIterations && r.iterations < N) r.reason = StopReason::MaxEvaluations;
  return r;
}

}  // namespace

SearchResult runHpso(const Objective& f, const SearchBounds& b, const HpsoOptions& o) {
  checkValid(o);
  Tracker tr(f, b, o.common);
  const int n = o.particles, D = b.dimension(), N = o.iterations;
  const Eigen::VectorXd range = b.upper - b.lower;
  const Eigen::VectorXd vmax = o.velocity_clamp * range;

  Swarm sw(b, n, o.initial, o.common.seed);
  auto& x = sw.x;
  auto& v = sw.v;
  const auto& pbest = sw.pbest;
  auto master = makeStream(o.common.seed, 0xFFFFFFFFULL);
  tr.swarmForDiversity = &x;

  if (!tr.budgetLeft(n)) throw std::invalid_argument("HPSO: the evaluation budget is smaller than one swarm");
  sw.evaluate(tr);
  bool warned = false;
  tr.endIteration(0, sw.score, N);

  int k = 1;
  for (; k <= N; ++k) {
    if (!tr.budgetLeft(n)) break;
    const Eigen::VectorXd xg = tr.best().x;
    // PSO update with self-adaptive coefficients.
    for (int i = 0; i < n; ++i) {
      const double g = (xg - pbest[i]).norm();
      const double w = hpsoCoefficient(o.w0, o.wf, g, k, N, i, o.paper_literal);
      const double c1 = hpsoCoefficient(o.c10, o.c1f, g, k, N, i, o.paper_literal);
      const double c2 = hpsoCoefficient(o.c20, o.c2f, g, k, N, i, o.paper_literal);
      if (!warned && !insideStabilityRegion(w, c1, c2)) {
        std::ostringstream s;
        s << "HPSO: coefficients (w, c1, c2) = (" << w << ", " << c1 << ", " << c2 << ") of particle " << i
          << " at iteration " << k << " are outside the stability region of Eq. (33) (w < 1, "
          << "c1 + c2 > 0, 4w - 4(c1 + c2) + 4 > 0, with r1 = r2 = 1)";
        tr.warnings.push_back(s.str());
        warned = true;
      }
      sw.move(i, w, c1, c2, xg, vmax, b, o.bounds == HpsoOptions::BoundHandling::Reflect);
    }
    // GA step: crossover among the particles drawn with probability pc, paired at random.
    std::vector<int> chosen;
    for (int i = 0; i < n; ++i)
      if (uniform01(master) < o.pc) chosen.push_back(i);
    for (size_t j = chosen.size(); j > 1; --j) std::swap(chosen[j - 1], chosen[static_cast<size_t>(uniform01(master) * j) % j]);
    for (size_t j = 0; j + 1 < chosen.size(); j += 2) {
      Eigen::VectorXd& a = x[chosen[j]];
      Eigen::VectorXd& c = x[chosen[j + 1]];
      if (o.crossover == HpsoOptions::Crossover::Sbx) {
        search_detail::sbxCrossover(b, o.sbx_eta, a, c, master);
      } else {
        const double alpha = uniform01(master);
        const Eigen::VectorXd a0 = a;
        a = alpha * a0 + (1 - alpha) * c;
        c = (1 - alpha) * a0 + alpha * c;
      }
    }
    // Mutation with probability pm.
    for (int i = 0; i < n; ++i) {
      if (uniform01(master) >= o.pm) continue;
      if (o.mutation == HpsoOptions::Mutation::Polynomial) {
        search_detail::polynomialMutation(b, o.polynomial_eta, x[i], master);
      } else {
        const int forced = std::min(D - 1, static_cast<int>(uniform01(master) * D));
        for (int d = 0; d < D; ++d)
          if (d == forced || uniform01(master) < 1.0 / D)
            x[i][d] += o.mutation_scale * range[d] * search_detail::standardNormal(master);
        search_detail::clampToBox(b, x[i], &v[i]);
      }
    }
    sw.evaluate(tr);
    if (tr.endIteration(k, sw.score, N)) break;
  }
  return finishRun(tr, k, N);
}

SearchResult runPso(const Objective& f, const SearchBounds& b, const PsoOptions& o) {
  checkValid(o);
  Tracker tr(f, b, o.common);
  const int n = o.particles, N = o.iterations;
  const Eigen::VectorXd vmax = o.velocity_clamp * (b.upper - b.lower);
  Swarm sw(b, n, o.initial, o.common.seed);
  tr.swarmForDiversity = &sw.x;
  if (!tr.budgetLeft(n)) throw std::invalid_argument("PSO: the evaluation budget is smaller than one swarm");
  sw.evaluate(tr);
  tr.endIteration(0, sw.score, N);
  int k = 1;
  for (; k <= N; ++k) {
    if (!tr.budgetLeft(n)) break;
    double w = o.w;
    if (o.inertia == PsoOptions::Inertia::LinearDecreasing) w = o.w_start + (o.w_end - o.w_start) * (k - 1.0) / N;
    const Eigen::VectorXd xg = tr.best().x;
    for (int i = 0; i < n; ++i) sw.move(i, w, o.c1, o.c2, xg, vmax, b, false);
    sw.evaluate(tr);
    if (tr.endIteration(k, sw.score, N)) break;
  }
  return finishRun(tr, k, N);
}

SearchResult runGa(const Objective& f, const SearchBounds& b, const GaOptions& o) {
  checkValid(o);
  Tracker tr(f, b, o.common);
  const int n = o.population, N = o.generations;
  std::vector<Eigen::VectorXd> x = initialSwarm(b, n, o.initial, o.common.seed);
  auto g = makeStream(o.common.seed, 0xFFFFFFFFULL);
  tr.swarmForDiversity = &x;
  if (!tr.budgetLeft(n)) throw std::invalid_argument("GA: the evaluation budget is smaller than one population");
  std::vector<Score> score = tr.evaluate(x);
  tr.endIteration(0, score, N);
  auto tournament = [&]() {
    int best = static_cast<int>(uniform01(g) * n) % n;
    for (int t = 1; t < o.tournament; ++t) {
      const int c = static_cast<int>(uniform01(g) * n) % n;
      if (tr.order().better(score[c], score[best])) best = c;
    }
    return best;
  };
  int k = 1;
  for (; k <= N; ++k) {
    const int children = n - o.elites;
    if (!tr.budgetLeft(children)) break;
    std::vector<int> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int c) { return tr.order().better(score[a], score[c]); });
    std::vector<Eigen::VectorXd> next;
    for (int e = 0; e < o.elites; ++e) next.push_back(x[idx[e]]);
    std::vector<Eigen::VectorXd> offspring;
    while (static_cast<int>(offspring.size()) < children) {
      Eigen::VectorXd a = x[tournament()], c = x[tournament()];
      if (uniform01(g) < o.crossover_probability) search_detail::sbxCrossover(b, o.sbx_eta, a, c, g);
      search_detail::polynomialMutation(b, o.mutation_eta, a, g);
      search_detail::polynomialMutation(b, o.mutation_eta, c, g);
      offspring.push_back(a);
      if (static_cast<int>(offspring.size()) < children) offspring.push_back(c);
    }
    const std::vector<Score> os = tr.evaluate(offspring);
    std::vector<Score> ns;
    for (int e = 0; e < o.elites; ++e) ns.push_back(score[idx[e]]);
    for (size_t j = 0; j < offspring.size(); ++j) {
      next.push_back(offspring[j]);
      ns.push_back(os[j]);
    }
    x = std::move(next);
    score = std::move(ns);
    if (tr.endIteration(k, score, N)) break;
  }
  return finishRun(tr, k, N);
}

TestFunction testFunction(const std::string& name) {
  if (name == "sphere")
    return {name, -5.12, 5.12, [](const double* x, int D) {
              double s = 0;
              for (int i = 0; i < D; ++i) s += x[i] * x[i];
              return s;
            }};
  if (name == "rosenbrock")
    return {name, -5.0, 10.0, [](const double* x, int D) {
              double s = 0;
              for (int i = 0; i + 1 < D; ++i) s += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
              return s;
            }};
  if (name == "rastrigin")
    return {name, -5.12, 5.12, [](const double* x, int D) {
              double s = 10.0 * D;
              for (int i = 0; i < D; ++i) s += x[i] * x[i] - 10 * std::cos(2 * M_PI * x[i]);
              return s;
            }};
  if (name == "ackley")
    return {name, -32.768, 32.768, [](const double* x, int D) {
              double a = 0, c = 0;
              for (int i = 0; i < D; ++i) {
                a += x[i] * x[i];
                c += std::cos(2 * M_PI * x[i]);
              }
              return -20 * std::exp(-0.2 * std::sqrt(a / D)) - std::exp(c / D) + 20 + M_E;
            }};
  if (name == "griewank")
    return {name, -600.0, 600.0, [](const double* x, int D) {
              double s = 0, p = 1;
              for (int i = 0; i < D; ++i) {
                s += x[i] * x[i] / 4000;
                p *= std::cos(x[i] / std::sqrt(i + 1.0));
              }
              return s - p + 1;
            }};
  if (name == "schwefel")
    return {name, -500.0, 500.0, [](const double* x, int D) {
              double s = 418.9828872724338 * D;
              for (int i = 0; i < D; ++i) s -= x[i] * std::sin(std::sqrt(std::abs(x[i])));
              return s;
            }};
  throw std::invalid_argument("unknown test function '" + name +
                              "' (sphere, rosenbrock, rastrigin, ackley, griewank, schwefel)");
}

// ---- The algorithms by name (SearchAlgorithm) ----

namespace {

// Validated options as an algorithm: a failed check throws its reason.
template <typename Algorithm, typename Options>
SearchAlgorithm validated(const Options& o) {
  checkValid(o);
  return Algorithm{o};
}

double setting(const AlgorithmSettings& s, const std::string& key, double def) {
  const auto it = s.find(key);
  return it == s.end() ? def : it->second;
}

std::vector<SearchAlgorithmEntry> makeRegistry() {
  std::vector<SearchAlgorithmEntry> r;
  const HpsoOptions h0;
  r.push_back({"hpso",
               {{"w0", h0.w0}, {"wf", h0.wf}, {"c10", h0.c10}, {"c1f", h0.c1f}, {"c20", h0.c20}, {"c2f", h0.c2f},
                {"pc", h0.pc}, {"pm", h0.pm}, {"paper_literal", h0.paper_literal ? 1.0 : 0.0, true}},
               [](const SearchCommon& common, int population, int iterations, const AlgorithmSettings& s) {
                 HpsoOptions o;
                 o.common = common;
                 o.particles = population;
                 o.iterations = iterations;
                 o.w0 = setting(s, "w0", o.w0);
                 o.wf = setting(s, "wf", o.wf);
                 o.c10 = setting(s, "c10", o.c10);
                 o.c1f = setting(s, "c1f", o.c1f);
                 o.c20 = setting(s, "c20", o.c20);
                 o.c2f = setting(s, "c2f", o.c2f);
                 o.pc = setting(s, "pc", o.pc);
                 o.pm = setting(s, "pm", o.pm);
                 o.paper_literal = setting(s, "paper_literal", o.paper_literal ? 1.0 : 0.0) != 0;
                 return validated<Hpso>(o);
               }});
  r.push_back({"pso", {}, [](const SearchCommon& common, int population, int iterations, const AlgorithmSettings&) {
                 PsoOptions o;
                 o.common = common;
                 o.particles = population;
                 o.iterations = iterations;
                 return validated<Pso>(o);
               }});
  r.push_back({"ga", {}, [](const SearchCommon& common, int population, int iterations, const AlgorithmSettings&) {
                 GaOptions o;
                 o.common = common;
                 o.population = population;
                 o.generations = iterations;
                 return validated<Ga>(o);
               }});
  for (const char* algorithm : {"pso", "pso-gen", "sga", "de", "sade", "cmaes"})
    r.push_back({std::string("pagmo-") + algorithm, {},
                 [algorithm](const SearchCommon& common, int population, int iterations, const AlgorithmSettings&) {
                   PagmoOptions o;
                   o.common = common;
                   o.algorithm = algorithm;
                   o.population = population;
                   o.evaluations = static_cast<long>(population) * (iterations + 1);
                   return validated<Pagmo>(o);
                 }});
  return r;
}

}  // namespace

const std::vector<SearchAlgorithmEntry>& searchAlgorithms() {
  static const std::vector<SearchAlgorithmEntry> registry = makeRegistry();
  return registry;
}

const std::vector<std::string>& searchAlgorithmNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& e : searchAlgorithms()) out.push_back(e.name);
    return out;
  }();
  return names;
}

const SearchAlgorithmEntry& searchAlgorithm(const std::string& name) {
  for (const auto& e : searchAlgorithms())
    if (e.name == name) return e;
  std::string all;
  for (const auto& n : searchAlgorithmNames()) all += (all.empty() ? "" : ", ") + n;
  throw std::invalid_argument("search algorithm '" + name + "' is not one of " + all);
}

SearchAlgorithm searchAlgorithmFromName(const std::string& name, const SearchCommon& common, int population,
                                        int iterations) {
  return searchAlgorithm(name).make(common, population, iterations, {});
}

}  // namespace aerom
