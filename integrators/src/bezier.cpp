#include "aerom/integrators/bezier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace aerom {
namespace {

// Splits the Bernstein coefficients of [a, b] at the midpoint into those of both halves.
void deCasteljauHalves(const double* c, int deg, double* left, double* right) {
  double w[kMaxBezierDegree + 1];
  for (int j = 0; j <= deg; ++j) w[j] = c[j];
  for (int k = 0; k <= deg; ++k) {
    left[k] = w[0];
    right[deg - k] = w[deg - k];
    for (int j = 0; j < deg - k; ++j) w[j] = 0.5 * (w[j] + w[j + 1]);
  }
}

}  // namespace

BernsteinMax bernsteinMax(const double* c, int deg, double floor) {
  if (deg < 0 || deg > kMaxBezierDegree) throw std::invalid_argument("bernsteinMax: degree out of range");
  struct Piece {
    double c[kMaxBezierDegree + 1];
    double a, w;  // [a, a + w]
  };
  double scale = 0;
  for (int j = 0; j <= deg; ++j) {
    if (!std::isfinite(c[j])) return {std::numeric_limits<double>::quiet_NaN(), 0.0};
    scale = std::max(scale, std::abs(c[j]));
  }
  const double tol = 4 * std::numeric_limits<double>::epsilon() * scale;
  BernsteinMax best{c[0], 0.0};
  if (c[deg] > best.value) best = {c[deg], 1.0};
  // Depth first: each pop pushes at most two halves and the width halves per level down to 1e-15
  // (50 levels), so the stack never holds more than 52 pieces.
  Piece stack[64];
  int size = 1;
  std::copy(c, c + deg + 1, stack[0].c);
  stack[0].a = 0;
  stack[0].w = 1;
  while (size > 0) {
    Piece& p = stack[size - 1];
    const double hull = *std::max_element(p.c, p.c + deg + 1);
    if (hull <= std::max(best.value, floor) + tol || p.w < 1e-15) {
      --size;
      continue;
    }
    // Split in place: the right half replaces the piece and the left half goes on top, so the
    // left is searched first (deCasteljauHalves reads its input before it writes the halves).
    const double a = p.a, half = 0.5 * p.w;
    Piece& r = p;
    Piece& l = stack[size++];
    deCasteljauHalves(p.c, deg, l.c, r.c);
    l.a = a;
    r.a = a + half;
    l.w = r.w = half;
    if (l.c[deg] > best.value) best = {l.c[deg], r.a};  // the curve's value at the midpoint
  }
  return best;
}

void bernsteinRestrict(const double* c, int deg, double a, double b, double* out) {
  if (deg < 0 || deg > kMaxBezierDegree) throw std::invalid_argument("bernsteinRestrict: degree out of range");
  if (!(0 <= a && a < b && b <= 1)) throw std::invalid_argument("bernsteinRestrict: needs 0 <= a < b <= 1");
  // Left part of a split at t: the first coefficient of every de Casteljau level.
  double w[kMaxBezierDegree + 1], left[kMaxBezierDegree + 1];
  std::copy(c, c + deg + 1, w);
  for (int k = 0; k <= deg; ++k) {
    left[k] = w[0];
    for (int j = 0; j < deg - k; ++j) w[j] = (1 - b) * w[j] + b * w[j + 1];
  }
  // Right part of a split of [0, b] at a / b: the last coefficient of every level.
  const double s = a / b;
  for (int k = 0; k <= deg; ++k) {
    out[deg - k] = left[deg - k];
    for (int j = 0; j < deg - k; ++j) left[j] = (1 - s) * left[j] + s * left[j + 1];
  }
}

Interval bernsteinRange(const double* c, int deg) {
  double neg[kMaxBezierDegree + 1];
  for (int j = 0; j <= deg; ++j) neg[j] = -c[j];
  const BernsteinMax hi = bernsteinMax(c, deg), lo = bernsteinMax(neg, deg);
  return Interval{-lo.value, hi.value, lo.u, hi.u};
}

double minimumDuration(const BezierTrajectory<double>& curve, const Eigen::VectorXd& qdot_max,
                       const Eigen::VectorXd& qddot_max) {
  const int n = curve.joints();
  if (qdot_max.size() != n || qddot_max.size() != n)
    throw std::invalid_argument("minimumDuration: one velocity and one acceleration limit per joint");
  // Work on the curve in u (T = 1): the stored differences divided by T give d/du directly.
  const BezierTrajectory<double> unit(curve.controlPoints(), 1.0);
  double T = 0;
  for (int i = 0; i < n; ++i) {
    if (!(qdot_max[i] > 0) || !(qddot_max[i] > 0))
      throw std::invalid_argument("minimumDuration: limits must be > 0 (joint " + std::to_string(i + 1) + ")");
    const auto b = unit.exactBounds(i);
    T = std::max(T, b.qdot.absMax() / qdot_max[i]);
    T = std::max(T, std::sqrt(b.qddot.absMax() / qddot_max[i]));
  }
  return T;
}

double minimumRestToRestTime(const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, const Eigen::VectorXd& qdot_max,
                             const Eigen::VectorXd& qddot_max, int* joint) {
  const Eigen::Index n = q0.size();
  if (qf.size() != n || qdot_max.size() != n || qddot_max.size() != n)
    throw std::invalid_argument("minimumRestToRestTime: q0, qf and the limits need one entry per joint");
  double least = 0;
  if (joint) *joint = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(qdot_max[i] > 0) || !(qddot_max[i] > 0))
      throw std::invalid_argument("minimumRestToRestTime: limits must be > 0 (joint " + std::to_string(i + 1) + ")");
    const double d = std::abs(qf[i] - q0[i]), v = qdot_max[i], a = qddot_max[i];
    const double t = d >= v * v / a ? d / v + v / a : 2 * std::sqrt(d / a);
    if (t > least) {
      least = t;
      if (joint) *joint = static_cast<int>(i);
    }
  }
  return least;
}

Eigen::MatrixXd elevateDegree(const Eigen::MatrixXd& P, int new_degree) {
  Eigen::MatrixXd Q = P;
  for (int m = static_cast<int>(P.cols()) - 1; m < new_degree; ++m) {
    // One step m -> m+1: Q'_j = j/(m+1) Q_{j-1} + (1 - j/(m+1)) Q_j.
    Eigen::MatrixXd R(Q.rows(), m + 2);
    R.col(0) = Q.col(0);
    R.col(m + 1) = Q.col(m);
    for (int j = 1; j <= m; ++j) {
      const double a = static_cast<double>(j) / (m + 1);
      R.col(j) = a * Q.col(j - 1) + (1 - a) * Q.col(j);
    }
    Q = R;
  }
  return Q;
}

BezierFormulation::BezierFormulation(Kind k, Eigen::VectorXd q0, Eigen::VectorXd qf, int degree)
    : kind_(k), q0_(std::move(q0)), qf_(std::move(qf)), degree_(degree) {
  if (q0_.size() != qf_.size() || q0_.size() == 0)
    throw std::invalid_argument("BezierFormulation: q0 and qf need the same, non-zero, length");
  if (!q0_.allFinite() || !qf_.allFinite()) throw std::invalid_argument("BezierFormulation: q0/qf not finite");
}

BezierFormulation BezierFormulation::paper(Eigen::VectorXd q0, Eigen::VectorXd qf, bool free_end) {
  BezierFormulation f(Kind::Paper, std::move(q0), std::move(qf), 5);
  f.free_end_ = free_end;
  return f;
}

BezierFormulation BezierFormulation::general(Eigen::VectorXd q0, Eigen::VectorXd qf, int degree, bool free_end) {
  if (degree <= 5 || degree > kMaxBezierDegree)
    throw std::invalid_argument("BezierFormulation: the general formulation needs 5 < degree <= " +
                                std::to_string(kMaxBezierDegree) + " (got " + std::to_string(degree) + ")");
  BezierFormulation f(Kind::General, std::move(q0), std::move(qf), degree);
  f.free_end_ = free_end;
  return f;
}

namespace {

// The weights of the control points P_0 .. P_m in q^(derivative)(u) (Eq. 27).
void controlPointWeights(int m, double T, int derivative, double u, double* w) {
  if (derivative < 0 || derivative > 2) throw std::invalid_argument("BezierFormulation::basis: derivative must be 0, 1 or 2");
  if (!(T > 0)) throw std::invalid_argument("BezierFormulation::basis: T must be > 0");
  u = std::clamp(u, 0.0, 1.0);
  double b[kMaxBezierDegree + 1];
  for (int j = 0; j <= m; ++j) w[j] = 0.0;
  if (derivative == 0) {
    detail::bernsteinBasis(m, u, b);
    for (int j = 0; j <= m; ++j) w[j] = b[j];
  } else if (derivative == 1) {
    detail::bernsteinBasis(m - 1, u, b);
    for (int j = 0; j < m; ++j) {
      w[j + 1] += m * b[j] / T;
      w[j] -= m * b[j] / T;
    }
  } else if (m >= 2) {
    detail::bernsteinBasis(m - 2, u, b);
    const double s = m * (m - 1) / (T * T);
    for (int j = 0; j < m - 1; ++j) {
      w[j] += s * b[j];
      w[j + 1] -= 2 * s * b[j];
      w[j + 2] += s * b[j];
    }
  }
}

}  // namespace

int BezierFormulation::decisionSlot(int j) const {
  // The slot of P_j in a joint's decision block, or -1 where P_j is pinned.
  const int m = degree_;
  return kind_ == Kind::Paper ? (j >= 3 ? 0 : -1)
                              : (j >= 3 && j <= m - 3) ? j - 3 : (free_end_ && j >= m - 2) ? m - 5 : -1;
}

void BezierFormulation::slotWeights(const double* w, double* out) const {
  const int per = pointsPerJoint();
  for (int k = 0; k < per; ++k) out[k] = 0.0;
  for (int j = 0; j <= degree_; ++j)
    if (const int slot = decisionSlot(j); slot >= 0) out[slot] += w[j];
}

void BezierFormulation::basisWeights(double T, int derivative, double u, double* out) const {
  double w[kMaxBezierDegree + 1];
  controlPointWeights(degree_, T, derivative, u, w);
  slotWeights(w, out);
}

DecisionBasis BezierFormulation::basis(double T, int derivative, double u) const {
  const int m = degree_, n = joints();
  double w[kMaxBezierDegree + 1];
  controlPointWeights(m, T, derivative, u, w);
  DecisionBasis out;
  out.w = Eigen::VectorXd(pointsPerJoint());
  slotWeights(w, out.w.data());
  out.c = Eigen::VectorXd::Zero(n);
  for (int j = 0; j <= m; ++j)
    if (decisionSlot(j) < 0)
      for (int i = 0; i < n; ++i) out.c[i] += w[j] * (j < 3 ? q0_[i] : qf_[i]);
  return out;
}

Eigen::VectorXd BezierFormulation::decisionFromControlPoints(const Eigen::MatrixXd& P) const {
  if (P.rows() != joints() || P.cols() != degree_ + 1)
    throw std::invalid_argument("decisionFromControlPoints: expected " + std::to_string(joints()) + " x " +
                                std::to_string(degree_ + 1) + " control points");
  Eigen::VectorXd x(decisionSize());
  const int per = pointsPerJoint();
  for (int i = 0; i < joints(); ++i) {
    if (kind_ == Kind::Paper) {
      x[i] = P(i, 5);
    } else {
      for (int k = 0; k < degree_ - 5; ++k) x[i * per + k] = P(i, 3 + k);
      if (free_end_) x[i * per + degree_ - 5] = P(i, degree_);
    }
  }
  return x;
}

Eigen::VectorXd BezierFormulation::straightLineDecision() const {
  Eigen::MatrixXd P(joints(), 6);
  for (int j = 0; j < 6; ++j) P.col(j) = j < 3 ? q0_ : qf_;
  return decisionFromControlPoints(elevateDegree(P, degree_));
}

}  // namespace aerom
