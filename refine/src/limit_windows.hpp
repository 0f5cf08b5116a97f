#pragma once
// The refine's position, velocity and acceleration limits (Eq. 19) at the exact extrema of the
// Bezier curves, as smooth constraints that follow the iterate: LimitWindows. Private to
// aerom::refine (refine.cpp); tests/test_refine.cpp checks its rows against finite differences.
// The PlanningProblem is borrowed: it must outlive the LimitWindows.
#include <cmath>
#include <optional>

#include "window_rows.hpp"

namespace aerom::detail {

// ---- Limits at the exact extrema (Eq. 19), as constraints that follow the iterate ----

enum class LimitKind { Q = 0, Qdot = 1, Qddot = 2 };  // the derivative order

// One curve q_i^(d)(u) of one joint and its windows. Every window [a, b] of u gives two
// constraints, one per side: g(x) = max_{u in [a, b]} s q_i^(d)(u; x) - s bound_s <= 0, s = +1
// (upper limit), -1 (lower). The max is exact (bernsteinMax on the window's Bernstein
// coefficients), so the windows together say "the exact extrema hold", not "samples hold".
// The curve is linear in x, so at the window's maximizer u* g is the linear function
// s (w(u*) . x_i + c_i(u*)) - s bound, and its gradient is s w(u*) (Danskin's theorem: the max of
// a family of linear functions has the gradient of the maximizing one where that one is unique).
// This is the local reduction method for semi-infinite programs (Hettich & Kortanek 1993): the
// sample times move with the iterate instead of being added by exchange rounds, and no margin is
// needed. Windows keep each g smooth: a window holds at most a few of the curve's local extrema,
// so its maximizer rarely jumps between two of them.
struct LimitCurve {
  int joint;
  LimitKind kind;
};

class LimitWindows final : public WindowRows {
 public:
  // Every joint's qdot and qddot, and q where the start comes within 25 % of the range of a
  // position limit (position limits far from the start seldom bind; where one does, refineGeneral
  // adds its curve), each in `windows` equal windows of u.
  LimitWindows(const PlanningProblem& p, const Eigen::VectorXd& start, int windows, double tightening)
      : WindowRows(p, windows, tightening) {
    const BezierTrajectory<double> c(p.formulation.controlPoints(start.data()), p.T);
    const LimitMargins lm = exactLimitMargins(c, p.limits);
    for (int i = 0; i < p.model().nq(); ++i) {
      const double span = p.limits.q_max[i] - p.limits.q_min[i];
      if (std::min(lm.joints[i].margin_q_low, lm.joints[i].margin_q_high) < 0.25 * span)
        curves_.push_back({i, LimitKind::Q});
      curves_.push_back({i, LimitKind::Qdot});
      curves_.push_back({i, LimitKind::Qddot});
    }
    // The positions the curve is pinned to at u = 0 and u = 1 (q0, and q^f with a fixed end): a
    // bound tightened past one of them could not be met by any x.
    for (int end = 0; end < 2; ++end) {
      const DecisionBasis b = p.formulation.basis(p.T, 0, end);
      pinned_[end] = b.w.isZero(0) ? std::optional<Eigen::VectorXd>(b.c) : std::nullopt;
    }
    // d P_k / d x for one joint's slots (the same for every joint): control point k of joint 0 at
    // each unit decision slot, less at zero. And whether the three control points at each end are
    // pinned together (P0 = P1 = P2 = q0; P_{m-2} = P_{m-1} = P_m = q^f with a fixed end), which
    // gives the curve a triple root there (divided rows, below).
    const int per = p.formulation.pointsPerJoint();
    const Eigen::MatrixXd P0 = p.formulation.controlPoints(Eigen::VectorXd::Zero(p.decisionSize()).eval().data());
    const int m = static_cast<int>(P0.cols()) - 1;
    dP_ = Eigen::MatrixXd::Zero(m + 1, per);
    for (int slot = 0; slot < per; ++slot) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(p.decisionSize());
      e[slot] = 1;
      dP_.col(slot) = (p.formulation.controlPoints(e.data()).row(0) - P0.row(0)).transpose();
    }
    for (int end = 0; end < 2; ++end) {
      const int k0 = end == 0 ? 0 : m - 2;
      triple_[end] = pinned_[end] && m >= 6 && dP_.middleRows(k0, 3).isZero(0) &&
                     (P0.middleCols(k0, 3).colwise() - P0.col(k0)).isZero(0);
    }
  }

  // Rows: per curve (in this order), per window w (u in [w, w + 1] / windows), the upper side,
  // then the lower one.
  const std::vector<LimitCurve>& curves() const { return curves_; }
  int size() const override { return 2 * windows_ * static_cast<int>(curves_.size()); }
  bool has(int joint, LimitKind kind) const {
    return std::any_of(curves_.begin(), curves_.end(), [&](const LimitCurve& c) { return c.joint == joint && c.kind == kind; });
  }
  void add(int joint, LimitKind kind) {
    curves_.push_back({joint, kind});
    invalidate();
  }

  // Per row, half the tightening in the row's units (limit_tightening times the limit or the
  // range), so that a row NLopt accepts holds the true limit; no more than the room left between
  // the true limit and a bound relaxed to a pinned end (windowBounds).
  std::vector<double> tolerances() const override {
    std::vector<double> tol;
    for (const LimitCurve& c : curves_)
      for (int w = 0; w < windows_; ++w) {
        const Bounds bd = windowBounds(c, w);
        tol.push_back(std::min(0.5 * tightening_ * bd.scale, bd.room_hi));
        tol.push_back(std::min(0.5 * tightening_ * bd.scale, bd.room_lo));
      }
    return tol;
  }

  // Per row (the order of tolerances()): the velocity or acceleration limit, 0 for a position row.
  std::vector<double> relaxations() const override {
    std::vector<double> r;
    for (const LimitCurve& c : curves_)
      r.insert(r.end(), 2 * windows_, c.kind == LimitKind::Q ? 0.0 : bounds(c).scale);
    return r;
  }
  std::vector<double> certifiedRelaxations(const LimitCertificate& e) const override {
    std::vector<double> r;
    for (const LimitCurve& c : curves_) {
      const double f = e.velocity_acceleration_excess[c.joint];
      r.insert(r.end(), 2 * windows_, c.kind == LimitKind::Q || !(f > 0) ? 0.0 : bounds(c).scale * f);  // not inf * 0
    }
    return r;
  }

 private:
  // A curve's bounds, shrunk by the tightening (relative to `scale`: the range of a position
  // limit, the velocity or acceleration limit).
  // room_lo, room_hi: how far beyond lo and hi the true limits lie. divided_lo, divided_hi: the
  // pinned end (0: u = 0, 1: u = 1) whose three equal control points sit on that relaxed bound,
  // where that side's row is a divided one (dividedRow); -1 for a plain row.
  struct Bounds {
    double lo, hi, scale, room_lo, room_hi;
    int divided_lo = -1, divided_hi = -1;
  };
  Bounds bounds(const LimitCurve& c) const {
    const auto& L = p_.limits;
    const int i = c.joint;
    if (c.kind == LimitKind::Q) {
      const double span = L.q_max[i] - L.q_min[i];
      return {L.q_min[i] + tightening_ * span, L.q_max[i] - tightening_ * span, span, tightening_ * span, tightening_ * span};
    }
    const double lim = c.kind == LimitKind::Qdot ? L.qdot_max[i] : L.qddot_max[i];
    return {-lim * (1 - tightening_), lim * (1 - tightening_), lim, tightening_ * lim, tightening_ * lim};
  }
  // The bounds of one window: a position bound tightened past the value the curve is pinned to at
  // an end of the window (q0 at u = 0, q^f at u = 1, within limit_tightening of a limit or on it)
  // is relaxed to that value, which every x gives; before, no start could meet that window's row
  // and every solve ran to its caps (q0 on a position limit: 7 of 8 starts infeasible after
  // 3000-3500 evaluations each).
  Bounds windowBounds(const LimitCurve& c, int w) const {
    Bounds bd = bounds(c);
    if (c.kind != LimitKind::Q) return bd;  // qdot and qddot are 0 at the pinned ends
    const auto& L = p_.limits;
    for (int end = 0; end < 2; ++end) {
      if (!pinned_[end] || w != (end == 0 ? 0 : windows_ - 1)) continue;
      const double v = (*pinned_[end])[c.joint];
      if (v > bd.hi) {
        bd.hi = v;
        bd.room_hi = std::max(0.0, L.q_max[c.joint] - v);
        if (triple_[end]) bd.divided_hi = end;
      }
      if (v < bd.lo) {
        bd.lo = v;
        bd.room_lo = std::max(0.0, v - L.q_min[c.joint]);
        if (triple_[end]) bd.divided_lo = end;
      }
    }
    return bd;
  }

  // The row of window [a, b] on side s (+1: q <= v, -1: q >= v) whose end (0: u = 0, 1: u = 1) is
  // pinned on the bound v by three equal control points. There the curve's window maximum is v
  // itself, at the pinned end, for every x that keeps the curve on the right side, and its
  // gradient vanishes, so SLSQP, which sees a row at 0 with no slope, ran to its cap. The curve
  // has a triple root at that end: s (q(u) - v) = u^3 h(u) (or (1 - u)^3 h(u)), h a polynomial
  // of degree m - 3 whose Bernstein coefficients are s (P_{k+3} - v) C(m, k+3) / C(m-3, k) (or
  // s (P_k - v) C(m, k) / C(m-3, k)). The row is max over the window of h times the window's
  // width cubed: <= 0 exactly when the curve keeps to the bound there, and its gradient at the
  // pinned end is that of h(0), a multiple of P3's (or P_{m-3}'s).
  double dividedRow(const Eigen::MatrixXd& P, int i, int end, double s, double v, double a, double b, double* J_row) const {
    const int m = static_cast<int>(P.cols()) - 1, n = m - 3, per = p_.formulation.pointsPerJoint();
    double h[kMaxBezierDegree + 1], piece[kMaxBezierDegree + 1], ratio[kMaxBezierDegree + 1];
    for (int k = 0; k <= n; ++k) {
      const int j = end == 0 ? k + 3 : k;
      ratio[k] = binomial(m, j) / binomial(n, k);
      h[k] = s * (P(i, j) - v) * ratio[k];
    }
    bernsteinRestrict(h, n, a, b, piece);
    const BernsteinMax mx = bernsteinMax(piece, n);
    const double u = a + mx.u * (b - a), width3 = std::pow(b - a, 3);
    double basis[kMaxBezierDegree + 1];  // of degree n at the maximizer, for the gradient
    bernsteinBasis(n, u, basis);
    for (int slot = 0; slot < per; ++slot) {
      double g = 0;
      for (int k = 0; k <= n; ++k) g += s * dP_(end == 0 ? k + 3 : k, slot) * ratio[k] * basis[k];
      J_row[i * per + slot] = width3 * g;
    }
    return width3 * mx.value;
  }

  static double binomial(int n, int k) {
    double r = 1;
    for (int j = 1; j <= k; ++j) r = r * (n - k + j) / j;
    return r;
  }

  void compute(const double* x, double* g, double* J) const override {
    const int nx = p_.decisionSize(), per = p_.formulation.pointsPerJoint();
    const BezierTrajectory<double> traj(p_.formulation.controlPoints(x), p_.T);
    double coeffs[kMaxBezierDegree + 1], piece[kMaxBezierDegree + 1];
    int row = 0;
    for (const LimitCurve& curve : curves_) {
      const int d = static_cast<int>(curve.kind), i = curve.joint;
      const auto& C = d == 0 ? traj.controlPoints() : d == 1 ? traj.firstDifferences() : traj.secondDifferences();
      const int deg = static_cast<int>(C.cols()) - 1;
      for (int w = 0; w < windows_; ++w) {
        const Bounds bd = windowBounds(curve, w);
        const double a = static_cast<double>(w) / windows_, b = static_cast<double>(w + 1) / windows_;
        for (double s : {1.0, -1.0}) {
          const int divided = s > 0 ? bd.divided_hi : bd.divided_lo;
          if (divided >= 0) {
            g[row] = dividedRow(traj.controlPoints(), i, divided, s, s > 0 ? bd.hi : bd.lo, a, b, J + static_cast<size_t>(row) * nx);
            ++row;
            continue;
          }
          for (int k = 0; k <= deg; ++k) coeffs[k] = s * C(i, k);
          bernsteinRestrict(coeffs, deg, a, b, piece);
          const double u = a + bernsteinMax(piece, deg).u * (b - a);
          const DecisionBasis basis = p_.formulation.basis(p_.T, d, u);
          const double value = basis.w.dot(Eigen::Map<const Eigen::VectorXd>(x + i * per, per)) + basis.c[i];
          g[row] = s > 0 ? value - bd.hi : bd.lo - value;
          for (int k = 0; k < per; ++k) J[static_cast<size_t>(row) * nx + i * per + k] = s * basis.w[k];
          ++row;
        }
      }
    }
  }

  std::vector<LimitCurve> curves_;
  std::optional<Eigen::VectorXd> pinned_[2];  // the positions at u = 0 and u = 1, where pinned
  bool triple_[2] = {false, false};           // three control points pinned together at that end
  Eigen::MatrixXd dP_;                        // d P_k / d (a joint's decision slots)
};

}  // namespace aerom::detail
