// The least value of a smooth function of time over an interval, from its samples: the exact
// extrema behind the refine's torque and collision rows (torqueRanges, cost/dynamics.hpp;
// CollisionWindows, refine) and the report's torque peaks.
//
//   min_{t in [times[k0], times[k1]]} f(t),  given values[k] = f(times[k]), k0 <= k <= k1.
//
// Every sample that is a local minimum of the samples within [k0, k1] (no neighbour inside the
// interval lower; a tie counts for both) and that the caller asks for (`polish(k)`: those that
// can matter, within reach of a bound) is polished by Brent's method (Boost.Math
// brent_find_minima, to half the double mantissa in t, which puts the value at a smooth minimum
// within rounding of the true one) on its bracket [times[k - 1], times[k + 1]] clipped to the
// interval; `visit(t, value)` is called for each, with t the sample itself where Brent did not
// beat it. Not only the smallest sample: it need not be beside the smallest value (a deeper,
// narrower dip between two samples elsewhere), and a minimum that followed whichever sample
// happened to be lower would jump between dips as the motion changes.
// A dip narrower than the samples' spacing that no sample sees is not found: the callers' dense
// checks (the accuracy check's at 1 ms, the report's) are what says so.
//
// Owns nothing; f and visit are called in the order of the samples.
#pragma once

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <cstdint>
#include <limits>

namespace aerom {

template <class F, class Polish, class Visit>
void polishSampledMinima(const double* times, const double* values, int k0, int k1, int max_iterations, F&& f,
                         Polish&& polish, Visit&& visit) {
  const int bits = std::numeric_limits<double>::digits / 2;
  for (int k = k0; k <= k1; ++k) {
    if ((k > k0 && values[k - 1] < values[k]) || (k < k1 && values[k + 1] < values[k]) || !polish(k)) continue;
    std::uintmax_t iterations = static_cast<std::uintmax_t>(max_iterations);
    const auto r = boost::math::tools::brent_find_minima(f, times[std::max(k - 1, k0)], times[std::min(k + 1, k1)],
                                                         bits, iterations);
    if (r.second < values[k])
      visit(r.first, r.second);
    else
      visit(times[k], values[k]);
  }
}

}  // namespace aerom
