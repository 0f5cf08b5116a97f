// Internal machinery shared by the search algorithms: thread pool, random streams, the tracker
// (best, history, stopping, top-k).
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "aerom/search.hpp"

namespace aerom::search_detail {

/// Fixed set of worker threads running parallel_for batches. Index i goes to exactly one worker;
/// results are stored by index, so the outcome does not depend on the thread count.
class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  int size() const { return static_cast<int>(workers_.size()) + 1; }
  void parallelFor(int n, const std::function<void(int index, int thread)>& fn);

 private:
  void work(int thread);
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int, int)>* job_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  int busy_ = 0;
  long generation_ = 0;
  bool stop_ = false;
};

/// A splitmix64-seeded 64-bit Mersenne Twister per stream.
std::mt19937_64 makeStream(std::uint64_t seed, std::uint64_t stream);

inline double uniform01(std::mt19937_64& g) { return std::generate_canonical<double, 64>(g); }
double standardNormal(std::mt19937_64& g);

/// Evaluates a batch of points in parallel and tracks the search state.
class Tracker {
 public:
  Tracker(const Objective& f, const SearchBounds& bounds, const SearchCommon& common);

  /// Evaluates every row x[i]; returns the scores by index.
  std::vector<Score> evaluate(const std::vector<Eigen::VectorXd>& x);
  /// Records the end of an iteration; returns true if a stopping rule fired (reason set).
  bool endIteration(int iteration, const std::vector<Score>& current, int max_iterations);
  /// Offers a point to the best-so-far and the candidate archive.
  void offer(const Eigen::VectorXd& x, const Score& s);
  SearchResult finish();

  const ScoreOrder& order() const { return common_.order; }
  const Candidate& best() const { return best_; }
  long evaluations() const { return evaluations_; }
  bool budgetLeft(int batch) const {
    return common_.max_evaluations <= 0 || evaluations_ + batch <= common_.max_evaluations;
  }
  std::vector<Eigen::VectorXd>* swarmForDiversity = nullptr;
  std::vector<std::string> warnings;

 private:
  const Objective& f_;
  const SearchBounds& bounds_;
  const SearchCommon& common_;
  ThreadPool pool_;
  Candidate best_;
  bool has_best_ = false;
  long evaluations_ = 0;
  int stall_ = 0;
  double last_key_ = std::numeric_limits<double>::infinity();
  double diagonal_ = 1;
  std::vector<IterationRecord> history_;
  std::vector<Candidate> archive_;  // improved points, for the top-k
  StopReason reason_ = StopReason::MaxIterations;
  int iterations_ = 0;
};

/// Uniform random point in the box.
Eigen::VectorXd uniformPoint(const SearchBounds& b, std::mt19937_64& g);
/// Puts x into the box (clamp), zeroing the velocity components that hit a bound (if v given).
void clampToBox(const SearchBounds& b, Eigen::VectorXd& x, Eigen::VectorXd* v);
/// Reflects x at the bounds (then clamps, for steps longer than the box), reversing v there.
void reflectIntoBox(const SearchBounds& b, Eigen::VectorXd& x, Eigen::VectorXd* v);
/// SBX crossover of a and b in place (Deb & Agrawal 1995), bounded.
void sbxCrossover(const SearchBounds& b, double eta, Eigen::VectorXd& a, Eigen::VectorXd& c, std::mt19937_64& g);
/// Polynomial mutation (Deb 1996) of each coordinate with probability 1/D (at least one), bounded.
void polynomialMutation(const SearchBounds& b, double eta, Eigen::VectorXd& x, std::mt19937_64& g);

}  // namespace aerom::search_detail
