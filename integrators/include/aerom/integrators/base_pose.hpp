// aerom/integrators/base_pose.hpp: base-pose reconstruction along a joint trajectory (Eq. 15).
//
// The ODE, on SE(3) (model-notes section 2; Eq. 15 integrates an angular velocity as if it were
// the derivative of an attitude 3-vector, which it is not):
//     Rdot = R [w_0(t)]x,    pdot = R v_0(t),
// with (w_0, v_0) the base body twist of kinematics.hpp driven by q(t), qdot(t) of a Bezier
// trajectory; R (base frame -> inertial frame) is carried as a unit quaternion, p is the inertial
// position of the base CoM (m). The twist depends on time only (not on the base pose), so the ODE
// is a reconstruction driven by a known signal.
//
// Methods (IntegratorKind):
//  - CvodeAdams / CvodeBdf: SUNDIALS CVODE (variable order, variable step, Newton iteration with a
//    dense linear solver and a Jacobian by automatic differentiation, or optionally fixed-point
//    iteration), state (qw,qx,qy,qz,px,py,pz)
//    in R^7; the quaternion norm drifts within the tolerance and is reported, the attitude is
//    reported normalized. Output at the sample times by CVODE's dense output (CVodeGetDky).
//  - Rk4: classical RK4 on the same R^7 state, fixed steps.
//  - LieRkmk4: Runge-Kutta-Munthe-Kaas of order 4 on SO(3) x R^3 (classical RK4 tableau in the Lie
//    algebra, dexp^{-1} truncated after the [Omega,[Omega,w]] term): the attitude stays on SO(3)
//    to rounding.
//  - Magnus4: the 4th-order Magnus method with two Gauss points for the attitude,
//      R(t+h) = R(t) exp([Omega]x),  Omega = h/2 (w1 + w2) + sqrt(3)/12 h^2 (w1 x w2),
//      w_i = w_0(t + c_i h), c = 1/2 -+ sqrt(3)/6,
//    and the position in closed form from the conserved linear momentum: the system CoM
//    r_g = p + R rho_g(q) is fixed, so p(t) = r_g - R(t) rho_g(q(t)) (docs/model.md). Two twist
//    evaluations per step; its CoM drift is zero by construction (rounding), so for this method
//    the CoM measure checks nothing and the position error follows the attitude error.
//  - Magnus6: the 6th-order Magnus method of Blanes, Casas & Ros (BIT 2000) with three Gauss
//    points, for Y' = A(t) Y (here A = -[w_0]x acting on R^T):
//      a1 = h A2, a2 = sqrt(15) h/3 (A3 - A1), a3 = 10 h/3 (A3 - 2 A2 + A1), C1 = [a1, a2],
//      C2 = -1/60 [a1, 2 a3 + C1], Omega = a1 + a3/12 + 1/240 [-20 a1 - a3 + C1, a2 + C2],
//    and the position from the CoM invariant as in Magnus4. Three twist evaluations per step.
//  Fixed-step methods report their step nodes t_k = k T / steps.
// Cost unit: one "twist evaluation" = one call of the base twist map (the only expensive part of the
// right-hand side). Fixed-step methods share the midpoint twist between RK stages 2 and 3, so a
// step costs 3 twist evaluations.
//
// Error measures, exact for the true solution: the system CoM r_g = p + R rho_g(q) stays fixed
// (zero linear momentum), and the quaternion norm stays 1.
//
// BaseMode::Fixed (paper case 1) integrates nothing: the pose stays at its initial value.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <functional>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/integrators/bezier.hpp"
#include "aerom/kinematics/kinematics.hpp"

namespace aerom {

/// Base pose: attitude R (base frame -> inertial), position of the base CoM in the inertial frame.
template <typename S>
struct BasePose {
  Eigen::Quaternion<S> attitude = Eigen::Quaternion<S>::Identity();
  Vec3<S> position = Vec3<S>::Zero();
};

enum class IntegratorKind { CvodeAdams, CvodeBdf, Rk4, LieRkmk4, Magnus4, Magnus6 };
IntegratorKind integratorFromName(const std::string& name);  // cvode-adams|cvode-bdf|rk4|lie|magnus4|magnus6
std::string integratorName(IntegratorKind k);
/// Every integrator's name, in the table's order (cvode_only: the two CVODE methods, which the
/// sensitivities need).
std::vector<std::string> integratorNames(bool cvode_only = false);

struct IntegratorSettings {
  IntegratorKind kind = IntegratorKind::CvodeAdams;
  double rtol = 1e-10;     // CVODE relative tolerance
  double atol = 1e-12;     // CVODE absolute tolerance (on every state component)
  long max_steps = 20000;  // CVODE: maximum internal steps over the whole trajectory
  // CVODE nonlinear solver: Newton with the dense linear solver and the AD Jacobian (default), or
  // fixed-point (functional) iteration, the classic choice for non-stiff Adams and cheaper here.
  bool cvode_fixed_point = false;
  int steps = 200;         // fixed-step methods: number of steps over [0, T]
  /// Each check in one place (Ceres style): false with "integrator.FIELD: reason". Steps are
  /// capped at 1e7 and max_steps at 1e9: beyond that a run is a typo and would not end.
  bool IsValid(std::string* error) const;
};

/// The most fixed integrator steps a case file, `simulate`, Python or the refine's accuracy check
/// use: beyond it one run takes minutes and gigabytes (one pose row per step).
constexpr int kMaxFixedSteps = 1000000;

/// The reference integration that plans are measured by (the plan report, the refine's accuracy
/// check): CVODE Adams at rtol 1e-12, atol 1e-14, at most 1e6 internal steps.
IntegratorSettings referenceIntegratorSettings();

/// Any failure of an integrator (CVODE's message and flag name included).
class IntegrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct IntegrationStats {
  long steps = 0;
  long twist_evaluations = 0;  // cost unit, see above
  long rhs_evaluations = 0;    // CVODE's own count of right-hand-side calls (fixed-step: 4 per step)
  long jacobian_evaluations = 0;
  long error_test_failures = 0;
  long nonlinear_failures = 0;
};

struct BasePoseSolution {
  std::vector<double> time;
  std::vector<BasePose<double>> pose;  // attitude as integrated (norm may drift for R^7 methods)
  IntegrationStats stats;
  std::vector<double> integrals;       // final values of the RunningIntegral, if one was given
};

/// Integrals int_0^T g(t, pose(t)) dt carried along by CVODE as quadrature variables
/// (CVodeQuadInit, included in the error control). The integrand gets the pose as integrated.
struct RunningIntegral {
  int size = 0;
  std::function<void(double t, const BasePose<double>& pose, double* g)> integrand;
};

/// Base twist along a trajectory: the right-hand side signal of the pose ODE. Owns its workspace.
template <typename S>
class BaseTwistSignal {
 public:
  BaseTwistSignal(const RobotModelTpl<S>& model, const BezierTrajectory<S>& trajectory, BaseMode mode)
      : model_(model), traj_(trajectory), mode_(mode), data_(model), q_(model.nq()), qd_(model.nq()) {
    if (trajectory.joints() != model.nq())
      throw std::invalid_argument("BaseTwistSignal: trajectory has " + std::to_string(trajectory.joints()) +
                                  " joints, robot has " + std::to_string(model.nq()));
  }
  BaseTwist<S> operator()(double t) {
    ++evaluations_;
    traj_.evaluate(t, &q_, &qd_);
    return baseTwist(model_, data_, q_, qd_, mode_);
  }
  /// The system CoM rho_g in B at q(t) (bodyPlacements, in the signal's workspace, no allocation);
  /// not a twist evaluation.
  const Vec3<S>& systemComAt(double t) {
    traj_.evaluate(t, &q_);
    bodyPlacements(model_, data_, q_);
    return data_.system_com;
  }
  long evaluations() const { return evaluations_; }
  const RobotModelTpl<S>& model() const { return model_; }
  const BezierTrajectory<S>& trajectory() const { return traj_; }
  BaseMode mode() const { return mode_; }
  /// The workspace: placements of the last call, inertias of the last twist evaluation
  /// (systemComAt, through bodyPlacements, leaves them).
  KinematicsDataTpl<S>& data() { return data_; }

 private:
  const RobotModelTpl<S>& model_;
  const BezierTrajectory<S>& traj_;
  BaseMode mode_;
  KinematicsDataTpl<S> data_;
  VecX<S> q_, qd_;
  long evaluations_ = 0;
};

namespace detail {

/// d/dt of (quaternion, position) for a given body twist; the rotation uses the normalized
/// quaternion so that R stays orthonormal while the R^7 methods let the norm drift.
template <typename S>
void poseDerivative(const Eigen::Quaternion<S>& q, const BaseTwist<S>& tw, Eigen::Quaternion<S>& qdot,
                    Vec3<S>& pdot) {
  const Eigen::Quaternion<S> w(S(0), tw.angular.x(), tw.angular.y(), tw.angular.z());
  const Eigen::Quaternion<S> d = q * w;
  qdot.coeffs() = S(0.5) * d.coeffs();
  pdot = q.normalized().toRotationMatrix() * tw.linear;
}

/// The same on the R^7 state y = (qw, qx, qy, qz, px, py, pz) of the CVODE paths, for a twist
/// (w, v) of another scalar type (state Jets with a double twist, or the reverse).
template <typename S, typename T>
void poseRhs(const S* y, const Vec3<T>& w, const Vec3<T>& v, decltype(S() * T())* ydot) {
  using R = decltype(S() * T());
  const Eigen::Quaternion<R> q{R(y[0]), R(y[1]), R(y[2]), R(y[3])};
  BaseTwist<R> tw;
  tw.angular = w.template cast<R>();
  tw.linear = v.template cast<R>();
  Eigen::Quaternion<R> qd;
  Vec3<R> pd;
  poseDerivative(q, tw, qd, pd);
  ydot[0] = qd.w();
  ydot[1] = qd.x();
  ydot[2] = qd.y();
  ydot[3] = qd.z();
  for (int i = 0; i < 3; ++i) ydot[4 + i] = pd[i];
}

template <typename S>
Eigen::Quaternion<S> quaternionExp(const Vec3<S>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S theta2 = phi.squaredNorm();
  S c, k;  // q = (cos(theta/2), k * phi), k = sin(theta/2)/theta
  if (theta2 < S(1e-10)) {
    c = S(1) - theta2 / S(8);
    k = S(0.5) - theta2 / S(48);
  } else {
    const S theta = sqrt(theta2);
    c = cos(theta / S(2));
    k = sin(theta / S(2)) / theta;
  }
  return Eigen::Quaternion<S>(c, k * phi.x(), k * phi.y(), k * phi.z());
}

}  // namespace detail

/// One classical RK4 step of size h from t on the R^7 state.
template <typename S>
void rk4Step(BaseTwistSignal<S>& twist, double t, double h, BasePose<S>& x) {
  using Q = Eigen::Quaternion<S>;
  const BaseTwist<S> w0 = twist(t), wm = twist(t + 0.5 * h), w1 = twist(t + h);
  Q k1q, k2q, k3q, k4q, tmp;
  Vec3<S> k1p, k2p, k3p, k4p;
  detail::poseDerivative(x.attitude, w0, k1q, k1p);
  tmp.coeffs() = x.attitude.coeffs() + S(0.5 * h) * k1q.coeffs();
  detail::poseDerivative(tmp, wm, k2q, k2p);
  tmp.coeffs() = x.attitude.coeffs() + S(0.5 * h) * k2q.coeffs();
  detail::poseDerivative(tmp, wm, k3q, k3p);
  tmp.coeffs() = x.attitude.coeffs() + S(h) * k3q.coeffs();
  detail::poseDerivative(tmp, w1, k4q, k4p);
  const S h6 = S(h / 6.0);
  x.attitude.coeffs() += h6 * (k1q.coeffs() + S(2) * k2q.coeffs() + S(2) * k3q.coeffs() + k4q.coeffs());
  x.position += h6 * (k1p + S(2) * k2p + S(2) * k3p + k4p);
}

/// One RKMK4 step on SO(3) x R^3: R(t+s) = R exp([Omega(s)]x) with, for body-frame angular
/// velocity, Omega' = dexp^{-1}_{-Omega}(w) = w + 1/2 Omega x w + 1/12 Omega x (Omega x w) + O(|Omega|^4).
template <typename S>
void rkmk4Step(BaseTwistSignal<S>& twist, double t, double h, BasePose<S>& x) {
  const BaseTwist<S> w0 = twist(t), wm = twist(t + 0.5 * h), w1 = twist(t + h);
  auto dexpinv = [](const Vec3<S>& u, const Vec3<S>& w) -> Vec3<S> {
    const Vec3<S> uw = u.cross(w);
    return w + S(0.5) * uw + S(1.0 / 12.0) * u.cross(uw);
  };
  auto rotate = [&](const Vec3<S>& u, const Vec3<S>& v) -> Vec3<S> {
    return (x.attitude * detail::quaternionExp(u)).toRotationMatrix() * v;
  };
  const Vec3<S> k1w = w0.angular;
  const Vec3<S> k1p = x.attitude.toRotationMatrix() * w0.linear;
  const Vec3<S> u2 = S(0.5 * h) * k1w;
  const Vec3<S> k2w = dexpinv(u2, wm.angular);
  const Vec3<S> k2p = rotate(u2, wm.linear);
  const Vec3<S> u3 = S(0.5 * h) * k2w;
  const Vec3<S> k3w = dexpinv(u3, wm.angular);
  const Vec3<S> k3p = rotate(u3, wm.linear);
  const Vec3<S> u4 = S(h) * k3w;
  const Vec3<S> k4w = dexpinv(u4, w1.angular);
  const Vec3<S> k4p = rotate(u4, w1.linear);
  const S h6 = S(h / 6.0);
  const Vec3<S> omega = h6 * (k1w + S(2) * k2w + S(2) * k3w + k4w);
  x.position += h6 * (k1p + S(2) * k2p + S(2) * k3p + k4p);
  x.attitude = x.attitude * detail::quaternionExp(omega);
}

/// Position at time t from the fixed system CoM rg: p = rg - R rho_g(q(t)) (Magnus methods).
template <typename S>
void closedFormPosition(BaseTwistSignal<S>& twist, double t, const Vec3<S>& rg, BasePose<S>& x) {
  x.position = rg - x.attitude.toRotationMatrix() * twist.systemComAt(t);
}

/// One Magnus4 step (see the header comment); `rg` is the fixed system CoM (inertial).
template <typename S>
void magnus4Step(BaseTwistSignal<S>& twist, double t, double h, const Vec3<S>& rg, BasePose<S>& x) {
  constexpr double c = 0.28867513459481288225;  // sqrt(3)/6
  const BaseTwist<S> w1 = twist(t + (0.5 - c) * h), w2 = twist(t + (0.5 + c) * h);
  const Vec3<S> omega = S(0.5 * h) * (w1.angular + w2.angular) +
                        S(std::sqrt(3.0) / 12.0 * h * h) * w1.angular.cross(w2.angular);
  x.attitude = x.attitude * detail::quaternionExp(omega);
  closedFormPosition(twist, t + h, rg, x);
}

namespace detail {
constexpr double kMagnus6Node = 0.38729833462074168852;  // sqrt(15)/10: Gauss points 1/2 -+ this

/// The Magnus6 exponent Omega (left form, for R^T; see the header comment) of one step of size h
/// from A_i = -w_0 at the three Gauss points.
template <typename S>
Vec3<S> magnus6Omega(const Vec3<S>& A1, const Vec3<S>& A2, const Vec3<S>& A3, double h) {
  const Vec3<S> a1 = S(h) * A2;
  const Vec3<S> a2 = S(std::sqrt(15.0) * h / 3.0) * (A3 - A1);
  const Vec3<S> a3 = S(10.0 * h / 3.0) * (A3 - S(2) * A2 + A1);
  const Vec3<S> C1 = a1.cross(a2);
  const Vec3<S> C2 = S(-1.0 / 60.0) * a1.cross(Vec3<S>(S(2) * a3 + C1));
  return a1 + a3 / S(12) + Vec3<S>(S(-20) * a1 - a3 + C1).cross(Vec3<S>(a2 + C2)) / S(240);
}

/// The step pattern of integrateFixedStepThrough: each interval between consecutive `times` (the
/// first from 0) is split into ceil(dt / max_step) equal steps; step(t, h) is called for each
/// step and node(k) after reaching times[k]. Throws on decreasing times.
template <typename Step, typename Node>
void forEachStepThrough(const std::vector<double>& times, double max_step, Step&& step, Node&& node) {
  double t = 0.0;
  for (size_t k = 0; k < times.size(); ++k) {
    const double target = times[k];
    if (target < t) throw IntegrationError("integrateFixedStepThrough: times must increase from 0");
    const double span = target - t;
    if (span > 0) {
      const int n = std::max(1, static_cast<int>(std::ceil(span / max_step - 1e-9)));
      const double h = span / n;
      for (int j = 0; j < n; ++j) step(t + j * h, h);
    }
    t = target;
    node(k);
  }
}
}  // namespace detail

/// One Magnus6 step (see the header comment).
template <typename S>
void magnus6Step(BaseTwistSignal<S>& twist, double t, double h, const Vec3<S>& rg, BasePose<S>& x) {
  constexpr double c = detail::kMagnus6Node;
  // Left form for R^T: A_i = -w_i; [a, b] = a x b on so(3).
  const Vec3<S> A1 = -twist(t + (0.5 - c) * h).angular, A2 = -twist(t + 0.5 * h).angular,
                A3 = -twist(t + (0.5 + c) * h).angular;
  const Vec3<S> omega_left = detail::magnus6Omega(A1, A2, A3, h);
  // R^T(t+h) = exp(Omega_left) R^T(t), so R(t+h) = R(t) exp(-Omega_left).
  x.attitude = x.attitude * detail::quaternionExp(Vec3<S>(-omega_left));
  closedFormPosition(twist, t + h, rg, x);
}

/// The fixed system CoM for a base pose at time t (inertial frame).
template <typename S>
Vec3<S> systemCom(BaseTwistSignal<S>& twist, double t, const BasePose<S>& x) {
  return x.position + x.attitude.normalized().toRotationMatrix() * twist.systemComAt(t);
}

inline bool isFixedStep(IntegratorKind k) { return k != IntegratorKind::CvodeAdams && k != IntegratorKind::CvodeBdf; }

/// One step of size h from t of a fixed-step method; rg is the fixed system CoM (Magnus methods).
template <typename S>
void fixedStep(BaseTwistSignal<S>& twist, IntegratorKind kind, double t, double h, const Vec3<S>& rg, BasePose<S>& x) {
  switch (kind) {
    case IntegratorKind::Rk4: rk4Step(twist, t, h, x); break;
    case IntegratorKind::LieRkmk4: rkmk4Step(twist, t, h, x); break;
    case IntegratorKind::Magnus4: magnus4Step(twist, t, h, rg, x); break;
    case IntegratorKind::Magnus6: magnus6Step(twist, t, h, rg, x); break;
    default: throw IntegrationError("not a fixed-step method");
  }
}

/// Fixed-step integration over [0, T]; returns the pose at every step node (steps + 1 of them).
/// Templated so that ceres::Jet control points (or model parameters) pass through.
template <typename S>
std::vector<BasePose<S>> integrateFixedStep(BaseTwistSignal<S>& twist, const BasePose<S>& initial,
                                            IntegratorKind kind, int steps) {
  if (steps < 1) throw IntegrationError("fixed-step integration: steps must be >= 1");
  if (!isFixedStep(kind)) throw IntegrationError("integrateFixedStep: not a fixed-step method");
  const double T = twist.trajectory().duration();
  const double h = T / steps;
  std::vector<BasePose<S>> out;
  out.reserve(steps + 1);
  BasePose<S> x = initial;
  out.push_back(x);
  const bool magnus = kind == IntegratorKind::Magnus4 || kind == IntegratorKind::Magnus6;
  const Vec3<S> rg = magnus ? systemCom(twist, 0.0, initial) : Vec3<S>::Zero();
  for (int k = 0; k < steps; ++k) {
    if (twist.mode() != BaseMode::Fixed) fixedStep(twist, kind, k * h, h, rg, x);
    out.push_back(x);
  }
  return out;
}

/// Fixed-step integration through the given increasing times in [0, T] (the first may be 0): each
/// interval between consecutive times is split into ceil(dt / max_step) equal steps. Returns the
/// pose at every given time. Used by the costs to land exactly on quadrature nodes.
template <typename S>
std::vector<BasePose<S>> integrateFixedStepThrough(BaseTwistSignal<S>& twist, const BasePose<S>& initial,
                                                   IntegratorKind kind, const std::vector<double>& times,
                                                   double max_step) {
  if (!isFixedStep(kind)) throw IntegrationError("integrateFixedStepThrough: not a fixed-step method");
  if (!(max_step > 0)) throw IntegrationError("integrateFixedStepThrough: max_step must be > 0");
  std::vector<BasePose<S>> out;
  out.reserve(times.size());
  BasePose<S> x = initial;
  const bool magnus = kind == IntegratorKind::Magnus4 || kind == IntegratorKind::Magnus6;
  const Vec3<S> rg = magnus && twist.mode() != BaseMode::Fixed ? systemCom(twist, 0.0, initial) : Vec3<S>::Zero();
  const bool fixed = twist.mode() == BaseMode::Fixed;
  detail::forEachStepThrough(
      times, max_step,
      [&](double t, double h) {
        if (!fixed) fixedStep(twist, kind, t, h, rg, x);
      },
      [&](size_t) { out.push_back(x); });
  return out;
}

/// Integrates the base pose over [0, T] with any method (double). sample_times (sorted, in [0, T])
/// are honoured by CVODE; fixed-step methods ignore them and report their step nodes. A
/// RunningIntegral is supported on the CVODE path only (the costs use Gauss-Legendre elsewhere).
BasePoseSolution integrateBasePose(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                   BaseMode mode, const BasePose<double>& initial,
                                   const IntegratorSettings& settings, const std::vector<double>& sample_times,
                                   const RunningIntegral* running = nullptr);

/// Drift of the exact invariants along a solution.
struct DriftMeasures {
  double com_drift = 0;             // max_k |r_g(t_k) - r_g(0)|, m
  double quaternion_norm_drift = 0; // max_k | |q(t_k)| - 1 |
};
DriftMeasures driftMeasures(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                            const BasePoseSolution& solution);

}  // namespace aerom
