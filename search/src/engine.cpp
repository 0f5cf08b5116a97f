#include "engine.hpp"

#include <cmath>
#include <stdexcept>

namespace aerom {

bool ScoreOrder::better(const Score& a, const Score& b) const {
  if (handling == ConstraintHandling::Penalty) return a.value + a.violation < b.value + b.violation;
  const bool fa = a.violation <= feasibility_tolerance, fb = b.violation <= feasibility_tolerance;
  if (fa != fb) return fa;
  if (fa) return a.value < b.value;
  return a.violation < b.violation;
}

double ScoreOrder::key(const Score& s) const {
  if (handling == ConstraintHandling::Penalty) return s.value + s.violation;
  // Feasibility rules: feasible scores keep their value; infeasible ones rank by violation, shifted
  // so that the scalar history stays monotone with the order (used only for reporting/stopping).
  return s.violation <= feasibility_tolerance ? s.value : s.value + s.violation;
}

void SearchBounds::validate() const {
  if (lower.size() != upper.size() || lower.size() == 0)
    throw std::invalid_argument("search bounds: lower and upper need the same, non-zero, size");
  for (int i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]))
      throw std::invalid_argument("search bounds: coordinate " + std::to_string(i) + " is not finite");
    if (!(lower[i] < upper[i]))
      throw std::invalid_argument("search bounds: coordinate " + std::to_string(i) + " has lower >= upper");
  }
}

std::string stopReasonName(StopReason r) {
  switch (r) {
    case StopReason::Epsilon: return "epsilon";
    case StopReason::Stalled: return "stalled";
    case StopReason::MaxIterations: return "max_iterations";
    case StopReason::MaxEvaluations: return "max_evaluations";
  }
  return "?";
}

ThreadPool::ThreadPool(int threads) {
  for (int t = 1; t < std::max(1, threads); ++t) workers_.emplace_back([this, t] { work(t); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::run(int thread) {
  for (int i; (i = next_.fetch_add(1)) < n_;) {
    try {
      (*job_)(i, thread);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (error_index_ < 0 || i < error_index_) {
        error_index_ = i;
        error_ = std::current_exception();
      }
    }
  }
}

void ThreadPool::work(int thread) {
  long seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    run(thread);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--busy_ == 0) done_.notify_all();
    }
  }
}

void ThreadPool::parallelFor(int n, const std::function<void(int, int)>& fn) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &fn;
    n_ = n;
    next_ = 0;
    busy_ = static_cast<int>(workers_.size());
    error_index_ = -1;
    error_ = nullptr;
    ++generation_;
  }
  if (!workers_.empty()) start_.notify_all();
  run(0);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0; });
    error = error_;
    error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

std::mt19937_64 makeStream(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return std::mt19937_64(z);
}

double standardNormal(std::mt19937_64& g) {
  // Box-Muller on our own uniforms: the same numbers with every standard library.
  double u1 = uniform01(g);
  while (u1 <= 0.0) u1 = uniform01(g);
  const double u2 = uniform01(g);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

namespace search_detail {

Tracker::Tracker(const Objective& f, const SearchBounds& bounds, const SearchCommon& common)
    : f_(f), bounds_(bounds), common_(common), pool_(common.threads) {
  bounds.validate();
  diagonal_ = (bounds.upper - bounds.lower).norm();
}

std::vector<Score> Tracker::evaluate(const std::vector<Eigen::VectorXd>& x) {
  std::vector<Score> out(x.size());
  pool_.parallelFor(static_cast<int>(x.size()), [&](int i, int thread) {
    Score s = f_(x[i].data(), thread);
    if (!std::isfinite(s.value) || !std::isfinite(s.violation) || s.violation < 0) {
      // A failed evaluation (e.g. integrator failure) ranks last, never as a best.
      s.value = std::numeric_limits<double>::max() / 4;
      s.violation = std::numeric_limits<double>::max() / 4;
    }
    out[i] = s;
  });
  evaluations_ += static_cast<long>(x.size());
  for (size_t i = 0; i < x.size(); ++i) offer(x[i], out[i]);
  return out;
}

void Tracker::offer(const Eigen::VectorXd& x, const Score& s) {
  if (!has_best_ || common_.order.better(s, best_.score)) {
    best_ = Candidate{x, s};
    has_best_ = true;
  }
  // Archive for the top-k: keep it small (4 top_k), sorted best first.
  const size_t cap = static_cast<size_t>(std::max(1, 4 * common_.top_k));
  if (archive_.size() < cap || common_.order.better(s, archive_.back().score)) {
    auto it = std::upper_bound(archive_.begin(), archive_.end(), s, [&](const Score& a, const Candidate& c) {
      return common_.order.better(a, c.score);
    });
    archive_.insert(it, Candidate{x, s});
    if (archive_.size() > cap) archive_.pop_back();
  }
}

bool Tracker::endIteration(int iteration, const std::vector<Score>& current, int max_iterations) {
  iterations_ = iteration;
  IterationRecord r;
  r.iteration = iteration;
  r.best = common_.order.key(best_.score);
  r.best_objective = best_.score.value;
  r.best_violation = best_.score.violation;
  // Each term divided first: fitnesses near the largest double (a penalty weight of 1e308) have a
  // finite mean whose sum would overflow.
  double mean = 0;
  for (const auto& s : current) mean += common_.order.key(s) / static_cast<double>(current.size());
  r.mean = current.empty() ? r.best : mean;
  if (swarmForDiversity && !swarmForDiversity->empty()) {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(bounds_.dimension());
    for (const auto& x : *swarmForDiversity) c += x;
    c /= swarmForDiversity->size();
    double d = 0;
    for (const auto& x : *swarmForDiversity) d += (x - c).norm();
    r.diversity = d / swarmForDiversity->size() / diagonal_;
  }
  r.evaluations = evaluations_;
  history_.push_back(r);
  if (common_.progress) common_.progress(r);

  if (iteration > 0) {
    const double change = std::abs(r.best - last_key_);
    if (change <= common_.stall_tolerance * std::max(std::abs(last_key_), 1e-300))
      ++stall_;
    else
      stall_ = 0;
  }
  last_key_ = r.best;
  const bool feasible = best_.score.violation <= common_.order.feasibility_tolerance ||
                        common_.order.handling == ConstraintHandling::Penalty;
  if (feasible && r.best <= common_.epsilon) {
    reason_ = StopReason::Epsilon;
    return true;
  }
  if (stall_ > common_.k_max) {
    reason_ = StopReason::Stalled;
    return true;
  }
  if (iteration >= max_iterations) {
    reason_ = StopReason::MaxIterations;
    return true;
  }
  return false;
}

SearchResult Tracker::finish() {
  SearchResult res;
  res.best = best_;
  res.iterations = iterations_;
  res.reason = reason_;
  res.evaluations = evaluations_;
  res.history = std::move(history_);
  res.warnings = warnings;
  const double min_dist = common_.distinct_distance * diagonal_;
  for (const auto& c : archive_) {
    bool distinct = true;
    for (const auto& t : res.top) distinct = distinct && (c.x - t.x).norm() > min_dist;
    if (distinct) res.top.push_back(c);
    if (static_cast<int>(res.top.size()) >= common_.top_k) break;
  }
  return res;
}

// Marks a stop by budget (the caller checks budgetLeft before a batch).
Eigen::VectorXd uniformPoint(const SearchBounds& b, std::mt19937_64& g) {
  Eigen::VectorXd x(b.dimension());
  for (int d = 0; d < x.size(); ++d) x[d] = b.lower[d] + uniform01(g) * (b.upper[d] - b.lower[d]);
  return x;
}

void clampToBox(const SearchBounds& b, Eigen::VectorXd& x, Eigen::VectorXd* v) {
  for (int d = 0; d < x.size(); ++d) {
    if (x[d] < b.lower[d]) {
      x[d] = b.lower[d];
      if (v) (*v)[d] = 0;
    } else if (x[d] > b.upper[d]) {
      x[d] = b.upper[d];
      if (v) (*v)[d] = 0;
    }
  }
}

void reflectIntoBox(const SearchBounds& b, Eigen::VectorXd& x, Eigen::VectorXd* v) {
  for (int d = 0; d < x.size(); ++d) {
    if (x[d] < b.lower[d]) {
      x[d] = 2 * b.lower[d] - x[d];
      if (v) (*v)[d] = -(*v)[d];
    } else if (x[d] > b.upper[d]) {
      x[d] = 2 * b.upper[d] - x[d];
      if (v) (*v)[d] = -(*v)[d];
    }
  }
  clampToBox(b, x, nullptr);
}

void sbxCrossover(const SearchBounds& b, double eta, Eigen::VectorXd& a, Eigen::VectorXd& c, std::mt19937_64& g) {
  for (int d = 0; d < a.size(); ++d) {
    const double u = uniform01(g);
    const double beta = u <= 0.5 ? std::pow(2 * u, 1.0 / (eta + 1)) : std::pow(1.0 / (2 * (1 - u)), 1.0 / (eta + 1));
    const double x1 = a[d], x2 = c[d];
    a[d] = 0.5 * ((1 + beta) * x1 + (1 - beta) * x2);
    c[d] = 0.5 * ((1 - beta) * x1 + (1 + beta) * x2);
  }
  clampToBox(b, a, nullptr);
  clampToBox(b, c, nullptr);
}

void polynomialMutation(const SearchBounds& b, double eta, Eigen::VectorXd& x, std::mt19937_64& g) {
  const int D = static_cast<int>(x.size());
  const int forced = std::min(D - 1, static_cast<int>(uniform01(g) * D));
  for (int d = 0; d < D; ++d) {
    if (d != forced && uniform01(g) >= 1.0 / D) continue;
    const double range = b.upper[d] - b.lower[d];
    const double u = uniform01(g);
    const double delta =
        u < 0.5 ? std::pow(2 * u, 1.0 / (eta + 1)) - 1 : 1 - std::pow(2 * (1 - u), 1.0 / (eta + 1));
    x[d] += delta * range;
  }
  clampToBox(b, x, nullptr);
}

}  // namespace search_detail
}  // namespace aerom
