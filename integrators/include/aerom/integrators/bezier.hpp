// aerom/integrators/bezier.hpp: Bezier joint trajectories (paper Eq. 24-28) and Eq. (20).
//
// q_i(t) = sum_{j=0}^{m} b_{j,m}(u) P_ij,  b_{j,m}(u) = C(m,j) (1-u)^(m-j) u^j,  u = t/T in [0, 1].
// Derivatives are Bezier curves of the control-point differences (Eq. 27):
//   qdot_i  = (m/T)        sum_j b_{j,m-1}(u) (P_i,j+1 - P_ij),
//   qddot_i = (m(m-1)/T^2) sum_j b_{j,m-2}(u) (P_i,j+2 - 2 P_i,j+1 + P_ij),
// so bounds follow conservatively from the control points (convex hull) and exactly from the
// roots of the next derivative.
//
// Lives in aerom::integrators because it is the driving signal of the base-pose ODE (Eq. 15):
// the kinematics layer below knows nothing of time, and every layer above (costs, search, refine)
// reaches trajectories through this one type.
//
// Templated on the scalar of the control points (time stays double: T is fixed per problem), so a
// Jet decision vector flows into q(t), qdot(t), qddot(t). Evaluation allocates nothing.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace aerom {

/// Highest supported curve degree (basis values are kept on the stack).
constexpr int kMaxBezierDegree = 24;

namespace detail {
/// Bernstein basis b_{j,deg}(u), j = 0..deg, by the de Casteljau-stable recurrence.
inline void bernsteinBasis(int deg, double u, double* b) {
  b[0] = 1.0;
  const double v = 1.0 - u;
  for (int k = 1; k <= deg; ++k) {
    double saved = 0.0;
    for (int j = 0; j < k; ++j) {
      const double tmp = b[j];
      b[j] = saved + v * tmp;
      saved = u * tmp;
    }
    b[k] = saved;
  }
}
}  // namespace detail

/// Range of a scalar polynomial given by its Bernstein coefficients, and where (u in [0, 1]) the
/// extremes are attained (the hull bounds leave the locations at -1: not known).
struct Interval {
  double lo, hi;
  double u_lo = -1, u_hi = -1;
  double absMax() const { return std::max(std::abs(lo), std::abs(hi)); }
  /// Where |.| is largest (u of hi or of lo).
  double uAbsMax() const { return std::abs(hi) >= std::abs(lo) ? u_hi : u_lo; }
};

/// Certified maximum over u in [0, 1] of the polynomial with Bernstein coefficients c[0..deg], by
/// branch and bound on de Casteljau halves: a half whose coefficients (its convex hull, a rigorous
/// upper bound) do not exceed max(best value found, `floor`) is dropped; the end coefficients of
/// every half are values of the curve. Stops when the hull of every live half is within
/// 4 eps max|c| of the best value. Returns the maximum and its location u (or, when the maximum
/// is at most `floor`, some value <= floor: the hull certificate is enough then). A coefficient
/// that is not finite gives value NaN (a NaN hull never prunes: every half would be split to the
/// depth limit, 2^50 of them).
struct BernsteinMax {
  double value, u;
};
BernsteinMax bernsteinMax(const double* c, int deg, double floor = -HUGE_VAL);

/// Exact range over u in [0,1] (bernsteinMax of c and of -c), with locations.
Interval bernsteinRange(const double* c, int deg);

/// The Bernstein coefficients out[0..deg] of the same polynomial restricted to u in [a, b]
/// (0 <= a < b <= 1) and reparametrized to [0, 1]: two de Casteljau splits (at b, then at a / b).
void bernsteinRestrict(const double* c, int deg, double a, double b, double* out);

template <typename S>
class BezierTrajectory {
 public:
  using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;

  /// control_points: n x (m+1), rad; duration T > 0 in s.
  BezierTrajectory(Matrix control_points, double duration)
      : P_(std::move(control_points)), T_(duration) {
    const int m = degree();
    if (P_.rows() < 1 || m < 1) throw std::invalid_argument("BezierTrajectory: needs >= 1 joint and degree >= 1");
    if (m > kMaxBezierDegree) throw std::invalid_argument("BezierTrajectory: degree above kMaxBezierDegree");
    if (!(T_ > 0) || !std::isfinite(T_)) throw std::invalid_argument("BezierTrajectory: duration T must be > 0");
    D1_.resize(P_.rows(), m);
    for (int j = 0; j < m; ++j) D1_.col(j) = S(m) * (P_.col(j + 1) - P_.col(j));
    if (m >= 2) {
      D2_.resize(P_.rows(), m - 1);
      for (int j = 0; j < m - 1; ++j) D2_.col(j) = S(m - 1) * (D1_.col(j + 1) - D1_.col(j));
    }
  }

  int joints() const { return static_cast<int>(P_.rows()); }
  int degree() const { return static_cast<int>(P_.cols()) - 1; }
  double duration() const { return T_; }
  const Matrix& controlPoints() const { return P_; }
  /// Control points of dq/du (n x m) and d2q/du2 (n x (m-1)); divide by T, T^2 for time.
  const Matrix& firstDifferences() const { return D1_; }
  const Matrix& secondDifferences() const { return D2_; }

  /// q, qdot, qddot at time t (clamped to [0, T]); any output may be null.
  template <typename V>
  void evaluate(double t, V* q, V* qdot = nullptr, V* qddot = nullptr) const {
    const double u = std::clamp(t / T_, 0.0, 1.0);
    const int m = degree();
    double b[kMaxBezierDegree + 1];
    if (q) {
      detail::bernsteinBasis(m, u, b);
      combine(P_, b, m + 1, 1.0, *q);
    }
    if (qdot) {
      detail::bernsteinBasis(m - 1, u, b);
      combine(D1_, b, m, 1.0 / T_, *qdot);
    }
    if (qddot) {
      if (m < 2) {
        qddot->setZero();
      } else {
        detail::bernsteinBasis(m - 2, u, b);
        combine(D2_, b, m - 1, 1.0 / (T_ * T_), *qddot);
      }
    }
  }

  /// Bounds of joint i over [0, T]: q (rad), qdot (rad/s), qddot (rad/s^2).
  struct JointBounds {
    Interval q, qdot, qddot;
  };
  /// Conservative: min/max of the control points of each derivative (convex-hull property).
  JointBounds hullBounds(int i) const {
    JointBounds b;
    b.q = rowRange(P_, i, 1.0);
    b.qdot = rowRange(D1_, i, 1.0 / T_);
    b.qddot = degree() >= 2 ? rowRange(D2_, i, 1.0 / (T_ * T_)) : Interval{0, 0};
    return b;
  }
  /// Exact extrema (double only).
  JointBounds exactBounds(int i) const {
    JointBounds b;
    b.q = exactRange(P_, i, 1.0);
    b.qdot = exactRange(D1_, i, 1.0 / T_);
    b.qddot = degree() >= 2 ? exactRange(D2_, i, 1.0 / (T_ * T_)) : Interval{0, 0};
    return b;
  }

 private:
  template <typename V>
  void combine(const Matrix& C, const double* b, int count, double scale, V& out) const {
    for (int i = 0; i < C.rows(); ++i) {
      S acc = S(0);
      for (int j = 0; j < count; ++j) acc += C(i, j) * b[j];
      out[i] = acc * scale;
    }
  }
  static Interval rowRange(const Matrix& C, int i, double scale) {
    double lo = valueOf(C(i, 0)), hi = lo;
    for (int j = 1; j < C.cols(); ++j) {
      lo = std::min(lo, valueOf(C(i, j)));
      hi = std::max(hi, valueOf(C(i, j)));
    }
    return Interval{lo * scale, hi * scale};
  }
  static Interval exactRange(const Matrix& C, int i, double scale) {
    std::vector<double> c(C.cols());
    for (int j = 0; j < C.cols(); ++j) c[j] = valueOf(C(i, j));
    Interval r = bernsteinRange(c.data(), static_cast<int>(C.cols()) - 1);
    return Interval{r.lo * scale, r.hi * scale, r.u_lo, r.u_hi};
  }
  static double valueOf(double x) { return x; }
  template <typename J>
  static double valueOf(const J& x) {
    return x.a;
  }

  Matrix P_, D1_, D2_;
  double T_;
};

/// Paper Eq. (20) with u = t/T: the shortest maneuver time for which |qdot_i| <= qdot_max_i and
/// |qddot_i| <= qddot_max_i everywhere, from the exact extrema of q'(u) and q''(u):
///   T = max_i max( max|q_i'| / qdot_max_i, sqrt(max|q_i''| / qddot_max_i) ).
/// The control points are those of the curve; the stored duration is ignored.
double minimumDuration(const BezierTrajectory<double>& unit_time_curve, const Eigen::VectorXd& qdot_max,
                       const Eigen::VectorXd& qddot_max);

/// The least time in which joint motions from q0 to qf, at rest at both ends (the Bezier
/// formulations pin qdot and qddot to 0 there), can keep |qdot| <= qdot_max and |qddot| <= qddot_max
/// (rad, rad/s, rad/s^2): per joint the bang-coast-bang time, |dq| / v + v / a where
/// |dq| >= v^2 / a, else 2 sqrt(|dq| / a) (the time-optimal profile of a double integrator); the
/// largest over the joints, with its index in `joint`. No motion of a shorter T respects the limits.
double minimumRestToRestTime(const Eigen::VectorXd& q0, const Eigen::VectorXd& qf, const Eigen::VectorXd& qdot_max,
                             const Eigen::VectorXd& qddot_max, int* joint = nullptr);

/// Degree elevation: the same curve written with degree `new_degree` >= current degree.
Eigen::MatrixXd elevateDegree(const Eigen::MatrixXd& control_points, int new_degree);

/// How the decision vector enters q_i (derivative 0), qdot_i (1) or qddot_i (2) at u = t/T: the
/// formulation is linear in x, q_i^(d)(u) = sum_k w[k] x[i * per + k] + c[i], per = decisionSize / n
/// (the weights are the same for every joint; Eq. 24-28 with the pinned points in c).
struct DecisionBasis {
  Eigen::VectorXd w;  // per
  Eigen::VectorXd c;  // n
};

/// How a decision vector (the search/refine variables) becomes control points.
///  - Paper (Eq. 28): degree 5, P0 = P1 = P2 = q0, P3 = P4 = P5 = x (x in R^n is P_{i,5}).
///  - General: degree m > 5, P0 = P1 = P2 = q0 and P_{m-2} = P_{m-1} = P_m = qf pinned, so
///    q, qdot, qddot are exact at both ends; x = the interior points P_3..P_{m-3}, m-5 per joint,
///    stored joint-major: x[i*(m-5) + k] = P_{i, 3+k}.
///  - Free end (either kind, for an end-effector target instead of q^f): the final configuration
///    q(T) is a decision too, and qf is only its initial guess (the straight line's end). Paper:
///    x is P_{i,5} = q_i(T) already, so only the meaning changes (q(T) - qf is no constraint).
///    General: P_{m-2} = P_{m-1} = P_m = x[i*(m-4) + m-5], after the interior points (m-4 per
///    joint), so qdot and qddot still vanish at T.
class BezierFormulation {
 public:
  enum class Kind { Paper, General };

  static BezierFormulation paper(Eigen::VectorXd q0, Eigen::VectorXd qf, bool free_end = false);
  static BezierFormulation general(Eigen::VectorXd q0, Eigen::VectorXd qf, int degree, bool free_end = false);

  Kind kind() const { return kind_; }
  int degree() const { return degree_; }
  bool freeEnd() const { return free_end_; }
  int joints() const { return static_cast<int>(q0_.size()); }
  /// Decision entries per joint (the decision is joint-major).
  int pointsPerJoint() const { return kind_ == Kind::Paper ? 1 : degree_ - 5 + (free_end_ ? 1 : 0); }
  int decisionSize() const { return joints() * pointsPerJoint(); }
  /// Control point P_j's slot in a joint's decision block (0 .. pointsPerJoint() - 1), or -1 where
  /// P_j is pinned (to q0, or to q^f with a given end).
  int decisionSlot(int j) const;
  const Eigen::VectorXd& q0() const { return q0_; }
  const Eigen::VectorXd& qf() const { return qf_; }  // the end, or with a free end its guess

  template <typename S>
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> controlPoints(const S* x) const {
    const int n = joints(), m = degree_;
    Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> P(n, m + 1);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < 3; ++j) P(i, j) = S(q0_[i]);
      if (kind_ == Kind::Paper) {
        for (int j = 3; j <= 5; ++j) P(i, j) = x[i];
      } else {
        const int per = pointsPerJoint();
        for (int k = 0; k < m - 5; ++k) P(i, 3 + k) = x[i * per + k];
        for (int j = m - 2; j <= m; ++j) P(i, j) = free_end_ ? x[i * per + m - 5] : S(qf_[i]);
      }
    }
    return P;
  }
  /// The linear map x -> q^(derivative)(u) of a curve of duration T (see DecisionBasis).
  DecisionBasis basis(double T, int derivative, double u) const;
  /// DecisionBasis::w alone, into w[0 .. pointsPerJoint()), without allocating (the tangent
  /// propagation needs it at every Gauss point, and not the pinned points' part c).
  void basisWeights(double T, int derivative, double u, double* w) const;
  /// Inverse of controlPoints on curves of this formulation (throws on a degree mismatch).
  Eigen::VectorXd decisionFromControlPoints(const Eigen::MatrixXd& P) const;
  /// The straight line in joint space, q0 + (qf - q0) s(u) with s the quintic smoothstep, written
  /// in this formulation: the natural initial guess, and the paper formulation's only exact
  /// solution of dq = 0.
  Eigen::VectorXd straightLineDecision() const;

 private:
  void slotWeights(const double* w, double* out) const;  // control-point weights -> DecisionBasis::w
  BezierFormulation(Kind k, Eigen::VectorXd q0, Eigen::VectorXd qf, int degree);
  Kind kind_;
  Eigen::VectorXd q0_, qf_;
  int degree_;
  bool free_end_ = false;
};

}  // namespace aerom
