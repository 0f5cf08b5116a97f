// aerom/refine/limit_scale.hpp: whether any curve of the formulation can keep a joint's limits.
//
// In the general formulation with q^f given, joint i's curve is q_i^(d)(u) = w_d(u) . x_i + c_{d,i}(u)
// in its own m - 5 interior control points x_i alone (bezier.hpp, DecisionBasis), and its velocity
// and acceleration limits involve no other joint. So per joint the linear program on a set U of
// samples of u in (0, 1)
//     s_i(U) = min over (x_i, s) of s
//              s.t.  |qdot_i(u)| <= s qdot_max_i,  |qddot_i(u)| <= s qddot_max_i   for u in U
// bounds from below the least factor by which the joint's velocity and acceleration limits would
// have to be raised together for a curve of this degree and duration, at rest at both ends (the
// pinned points), to keep them over the whole motion: U is a subset of [0, 1], and the joint's range
// is left out (fewer constraints). Where s_i(U) > 1 (beyond the LP's tolerance, kLimitScaleTolerance)
// no motion of the formulation keeps joint i's limits, whatever the rest of the problem (torques,
// base, end effector) asks: a certificate, not the stall of a local solver. The LP's own curve
// bounds the factor from above by its exact peaks (bernsteinMax) over the limits. U starts as K
// uniform samples and each exchange round adds the places where the LP's curve peaks, until the two
// bounds agree to kLimitScaleExchangeRtol. A tighter bound than minimumRestToRestTime's, which holds
// for motions of any shape.
//
// Each LP is solved in the variables z = R x, Q R the QR factorization of the first round's rows
// (in x, Bernstein weights, conditioned like 2^m, which defeats a double simplex from degree 16 on),
// by GLPK's dual simplex (glp_simplex; the GLPK environment is per thread and freed after each
// call). Units: radians, seconds.
#pragma once

#include <vector>

#include "aerom/cost.hpp"

namespace aerom {

/// What the linear program above gives for one joint.
struct JointLimitScale {
  int joint = 0;            // 0-based
  double lower = 0;         // s_i(U): no curve keeps the limits raised by less
  double upper = 0;         // the LP curve's exact peaks over the limits: s_i <= upper
  double peak_qdot = 0;     // rad/s, that curve's exact peak |qdot| (0 without a velocity limit)
  double peak_qddot = 0;    // rad/s^2, its exact peak |qddot| (0 without an acceleration limit)
  /// Whether no curve of the formulation keeps the joint's limits (lower > 1 + tolerance).
  bool unattainable() const;
};

/// The LP's feasibility tolerance on its scaled rows (GLPK's tol_bnd, 1e-7) and the Bernstein
/// weights' rounding, with room: a lower bound above 1 + this is above 1.
constexpr double kLimitScaleTolerance = 1e-6;

/// The exchange rounds (below) stop where the LP curve's exact peaks are within this of its bound
/// (relative), or after kLimitScaleExchangeRounds.
constexpr double kLimitScaleExchangeRtol = 1e-9;
constexpr int kLimitScaleExchangeRounds = 50;

/// Default sample count K of leastLimitScales: the first round's uniform samples per limited
/// derivative. Each round after it adds the places where the LP's curve peaks (an exchange method,
/// as Remez's), so the bound rises to the exact factor; every round's samples are still a subset
/// of [0, 1], so its bound is a lower bound.
constexpr int kLimitScaleSamples = 32;

/// s_i for every joint with a finite velocity or acceleration limit, in the general formulation
/// with q^f given (fixed end); empty otherwise (the paper formulation's one curve to q^f is the
/// quintic, whose peaks Eq. 20 gives; a free end can stay at q0).
///  - `samples`: K, in [2, 100000]; the bound holds for any K, and K (at least 2 (m - 5)) sets
///    where the rounds start.
///  - `tight`: false (default), the rounds stop once the question is decided: a curve keeps the
///    limits (upper <= 1; lower is then 0 where the straight line already does, no LP set up) or
///    the lower bound is above 1 + kLimitScaleTolerance. True: they go on until the bounds agree
///    to kLimitScaleExchangeRtol or stall at the LP's accuracy (1e-5 relative or closer on degrees
///    up to 24: tests/test_refine.cpp, LimitScale).
/// A round GLPK fails to solve ends the rounds, the bounds as found so far (both still valid).
/// std::invalid_argument on `samples` out of range, a T that is not > 0 and finite, and limits
/// whose sizes are not the joints'.
std::vector<JointLimitScale> leastLimitScales(const BezierFormulation& formulation, double T, const JointLimits& limits,
                                              int samples = kLimitScaleSamples, bool tight = false);

}  // namespace aerom
