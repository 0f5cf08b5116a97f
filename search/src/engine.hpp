// Internal machinery shared by the search algorithms: the tracker (best, history, stopping, top-k)
// and the box operators; the thread pool and random streams are public (aerom/search/parallel.hpp).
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
#include "aerom/search/parallel.hpp"

namespace aerom::search_detail {

using aerom::makeStream;
using aerom::standardNormal;
using aerom::ThreadPool;
using aerom::uniform01;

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
