#pragma once
// The refine's `smooth` variables (RefineOptions::Variables::Smooth): coordinates z of the general
// formulation's decision x in which a unit step is a unit of acceleration energy. Private to
// aerom::refine (refine.cpp); tests/test_refine.cpp checks the basis and the maps.
//
// Per joint, the decision slots s (the interior control points, and a free end's) move the curve
// by dq(u) = sum_s x_s phi_s(u), phi_s the sum of the Bernstein polynomials of the control points
// in slot s. The acceleration norm of such a change,
//     |dq|_A^2 = int_0^1 (d^2 dq / du^2)^2 du = x^T G x,
//     G = D^T M D,   D(r, s) = m (m - 1) sum_{j in s} (delta^2)_{r j},
//     M(r, t) = C(k, r) C(k, t) / ((2k + 1) C(2k, r + t)),   k = m - 2,
// is exact: the second derivative of a degree-m curve is the degree-(m-2) curve of the second
// differences of its control points, and M is the Gram matrix of the Bernstein basis of degree k
// on [0, 1]. G is positive definite (a change with zero acceleration that starts at rest at q0 is
// zero). With G = L L^T (Cholesky) and x = T z, T = c L^-T, the change of z by a unit vector has
// acceleration norm c, the same in every direction: SLSQP's first quasi-Newton model, the
// identity in the variables it is given, becomes c^-2 G in x, the acceleration energy, instead of
// the control points' sum of squares. c = det(L)^(1/per) makes det T = 1 (the variables' volume,
// and so their overall scale, is that of x). T is the same for every joint (it depends on the
// degree and on whether the end is free) and does not depend on T_s: time scaling is a factor of
// G, which c takes out. The NLP and its minima are the same in z; SLSQP's path differs.
//
// Why: a step in the control points moves the curve locally, and at high degree the Bernstein
// basis is badly conditioned in the norms the limits and the objective measure (docs/refine.md,
// "Smooth variables", gives what it measured). Owns its matrices; the formulation is read once.
#include "aerom/integrators/bezier.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>

namespace aerom::detail {

class SmoothVariables {
 public:
  // Needs the general formulation.
  explicit SmoothVariables(const BezierFormulation& f) : joints_(f.joints()), per_(f.pointsPerJoint()) {
    if (f.kind() != BezierFormulation::Kind::General)
      throw std::invalid_argument("SmoothVariables: needs the general formulation");
    const int m = f.degree(), k = m - 2;
    // D: the second-difference control points (degree k) of each slot's change, times m (m - 1).
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(k + 1, per_);
    for (int r = 0; r <= k; ++r)
      for (int d = 0; d < 3; ++d) {
        const int slot = f.decisionSlot(r + d);
        if (slot >= 0) D(r, slot) += m * (m - 1.0) * (d == 1 ? -2.0 : 1.0);
      }
    Eigen::MatrixXd M(k + 1, k + 1);
    for (int r = 0; r <= k; ++r)
      for (int t = 0; t <= k; ++t) M(r, t) = binomial(k, r) * binomial(k, t) / ((2.0 * k + 1) * binomial(2 * k, r + t));
    gram_ = D.transpose() * M * D;
    const Eigen::LLT<Eigen::MatrixXd> llt(gram_);
    if (llt.info() != Eigen::Success) throw std::logic_error("SmoothVariables: the acceleration Gram matrix is not positive definite");
    const Eigen::MatrixXd L = llt.matrixL();
    double log_det = 0;
    for (int s = 0; s < per_; ++s) log_det += std::log(L(s, s));
    scale_ = std::exp(log_det / per_);
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(per_, per_);
    T_ = scale_ * L.transpose().triangularView<Eigen::Upper>().solve(I);
    T_inv_ = L.transpose() / scale_;
  }

  // x = T z and z = T^-1 x, joint block by joint block (size joints * per each).
  Eigen::VectorXd toX(const double* z) const { return apply(T_, z); }
  Eigen::VectorXd toZ(const double* x) const { return apply(T_inv_, x); }
  // Rows of derivatives with respect to x (count rows, row r at rows + r * stride, its first
  // joints * per entries), turned in place into derivatives with respect to z: row T.
  void rowsToZ(double* rows, int count, int stride) const {
    if (!rows) return;
    Eigen::VectorXd block(per_);
    for (int r = 0; r < count; ++r)
      for (int j = 0; j < joints_; ++j) {
        double* b = rows + static_cast<size_t>(r) * stride + static_cast<size_t>(j) * per_;
        Eigen::Map<Eigen::VectorXd> row(b, per_);
        if (row.isZero(0)) continue;  // a limit row touches one joint's slots
        block.noalias() = T_.transpose() * row;
        row = block;
      }
  }

  const Eigen::MatrixXd& basis() const { return T_; }  // one joint's block
  const Eigen::MatrixXd& gram() const { return gram_; }  // G, one joint's
  double scale() const { return scale_; }              // c

 private:
  static double binomial(int n, int k) {
    double b = 1;
    for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
    return b;
  }
  Eigen::VectorXd apply(const Eigen::MatrixXd& A, const double* v) const {
    Eigen::VectorXd out(static_cast<Eigen::Index>(joints_) * per_);
    for (int j = 0; j < joints_; ++j)
      out.segment(static_cast<Eigen::Index>(j) * per_, per_).noalias() =
          A * Eigen::Map<const Eigen::VectorXd>(v + static_cast<size_t>(j) * per_, per_);
    return out;
  }

  int joints_, per_;
  Eigen::MatrixXd gram_, T_, T_inv_;
  double scale_ = 1;
};

}  // namespace aerom::detail
