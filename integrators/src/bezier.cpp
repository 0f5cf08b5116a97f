#include "aerom/integrators/bezier.hpp"

#include <string>

namespace aerom {
namespace {

double evalBernstein(const double* c, int deg, double u) {
  double b[kMaxBezierDegree + 1];
  detail::bernsteinBasis(deg, u, b);
  double s = 0;
  for (int j = 0; j <= deg; ++j) s += c[j] * b[j];
  return s;
}

}  // namespace

Interval bernsteinRange(const double* c, int deg) {
  Interval r{std::min(c[0], c[deg]), std::max(c[0], c[deg])};
  if (deg < 2) return r;
  // Derivative coefficients (up to the positive factor deg, irrelevant for roots).
  double d[kMaxBezierDegree];
  for (int j = 0; j < deg; ++j) d[j] = c[j + 1] - c[j];
  const int cells = 64 * deg;
  double u0 = 0.0, f0 = evalBernstein(d, deg - 1, 0.0);
  for (int k = 1; k <= cells; ++k) {
    const double u1 = static_cast<double>(k) / cells;
    const double f1 = evalBernstein(d, deg - 1, u1);
    if (f0 == 0.0 || (f0 < 0) != (f1 < 0)) {
      double a = u0, b = u1, fa = f0;
      for (int it = 0; it < 80 && b - a > 1e-16; ++it) {
        const double mid = 0.5 * (a + b);
        const double fm = evalBernstein(d, deg - 1, mid);
        if ((fm < 0) == (fa < 0) && fm != 0.0) {
          a = mid;
          fa = fm;
        } else {
          b = mid;
        }
      }
      const double v = evalBernstein(c, deg, 0.5 * (a + b));
      r.lo = std::min(r.lo, v);
      r.hi = std::max(r.hi, v);
    }
    u0 = u1;
    f0 = f1;
  }
  return r;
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

BezierFormulation BezierFormulation::paper(Eigen::VectorXd q0, Eigen::VectorXd qf) {
  return BezierFormulation(Kind::Paper, std::move(q0), std::move(qf), 5);
}

BezierFormulation BezierFormulation::general(Eigen::VectorXd q0, Eigen::VectorXd qf, int degree) {
  if (degree <= 5 || degree > kMaxBezierDegree)
    throw std::invalid_argument("BezierFormulation: the general formulation needs 5 < degree <= " +
                                std::to_string(kMaxBezierDegree) + " (got " + std::to_string(degree) + ")");
  return BezierFormulation(Kind::General, std::move(q0), std::move(qf), degree);
}

Eigen::VectorXd BezierFormulation::decisionFromControlPoints(const Eigen::MatrixXd& P) const {
  if (P.rows() != joints() || P.cols() != degree_ + 1)
    throw std::invalid_argument("decisionFromControlPoints: expected " + std::to_string(joints()) + " x " +
                                std::to_string(degree_ + 1) + " control points");
  Eigen::VectorXd x(decisionSize());
  for (int i = 0; i < joints(); ++i) {
    if (kind_ == Kind::Paper)
      x[i] = P(i, 5);
    else
      for (int k = 0; k < degree_ - 5; ++k) x[i * (degree_ - 5) + k] = P(i, 3 + k);
  }
  return x;
}

Eigen::VectorXd BezierFormulation::straightLineDecision() const {
  Eigen::MatrixXd P(joints(), 6);
  for (int j = 0; j < 6; ++j) P.col(j) = j < 3 ? q0_ : qf_;
  return decisionFromControlPoints(elevateDegree(P, degree_));
}

}  // namespace aerom
