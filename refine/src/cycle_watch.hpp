#pragma once
// Whether an SLSQP solve has stopped making progress by alternating between two iterates. Private
// to aerom::refine (refine.cpp); tests/test_refine.cpp feeds it sequences.
//
// SLSQP can alternate between two iterates on either side of a kink of the window extrema (a
// maximizer or minimizer jumping between two local extrema of nearly equal height): each
// evaluation returns to the objective of the one before last while the step between neighbours
// stays large, until max_evaluations. NLopt's ftol and xtol compare consecutive iterates and do not
// see it. CycleWatch counts the evaluations in a row with
//     |f_k - f_{k-2}| <= kReturn |f_k - f_{k-1}|   and   |f_k - f_{k-1}| > kStepRtol |f_k|
// and reports a cycle after kEvaluations of them. A converging solve fails the second test (its
// steps shrink to nothing) or the first (f_{k-2} is farther from f_k than f_{k-1} is); a solve
// that only crawls fails the first. Owns nothing.
#include <cmath>

namespace aerom::detail {

class CycleWatch {
 public:
  static constexpr int kEvaluations = 50;
  static constexpr double kReturn = 1e-4;
  static constexpr double kStepRtol = 1e-9;

  void reset() { seen_ = run_ = 0; }
  // The objective of the next evaluation; true once kEvaluations in a row returned to the one
  // before last (and for every evaluation after, until reset).
  bool add(double f) {
    f2_ = f1_;
    f1_ = f0_;
    f0_ = f;
    if (++seen_ < 3) return false;
    const double step = std::abs(f0_ - f1_), back = std::abs(f0_ - f2_);
    run_ = step > kStepRtol * std::abs(f0_) && back <= kReturn * step ? run_ + 1 : 0;
    return run_ >= kEvaluations;
  }

 private:
  double f0_ = 0, f1_ = 0, f2_ = 0;  // the last three objectives, newest first
  int seen_ = 0, run_ = 0;
};

}  // namespace aerom::detail
