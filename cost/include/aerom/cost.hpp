// aerom/cost.hpp: the planner's objective and constraints (paper Eq. 16-23) as functions of the
// decision vector x of a Bezier formulation (integrators/bezier.hpp).
//
// Terms, for the trajectory q(t) = Bezier(P(x)), t in [0, T], and the base pose (R(t), p(t)) it
// produces (base_pose.hpp):
//   Gamma_1 = int_0^T || e_b(t) ||_{M1} dt,   e_b = [p - p_ref; log(R_ref^T R)]   (m; rad)   Eq. (21)
//   Gamma_2 = int_0^T || q(t) - q0 ||_{M2} dt                                   (rad)      Eq. (22)
//   dq      = q(T) - qf                                                          (rad)      Eq. (18)
//   dchi_b  = [p(T) - p_des; log(R_des^T R(T))]                                  (m; rad)   Eq. (17)
//   dchi_e  = [p_e(T) - p_e,des; log(R_e,des^T R_e(T))], end effector by FK      (m; rad)   Eq. (16)
//   limits  = Eq. (19) at the exact extrema of q, qdot, qddot (exactLimitViolation below, what the
//             planner decides by), and, as a cheap conservative certificate only, the hull
//             violations over the control points: max(0, P - q_max) + max(0, q_min - P),
//             max(0, |q'(u) points|/T - qdot_max), max(0, |q''(u) points|/T^2 - qddot_max).
// Weighted norm, with M = diag(w) (one definition, used everywhere):
//   paper:   ||x||_M = || M x ||_2           (a linear weight: with w = 1/sin(pi/360), a 0.5 deg error -> ~1.0)
//   smooth:  sqrt(|| M x ||_2^2 + eps^2)     (differentiable at x = 0; the refine step uses it)
//   squared: || M x ||_2^2
// The paper norm is evaluated Jet-safely: at M x = 0 its derivative is taken as 0 (a subgradient),
// never NaN. M1 is ordered [position (3); attitude (3)], as the paper's [E3 O3; O3 E3/sin(pi/360)].
//
// Integrals: composite Gauss-Legendre quadrature (panels x points nodes over [0, T]) on the
// fixed-step paths (RK4, RKMK4, Magnus4 and Magnus6, the default: the integrator lands exactly on
// every node; templated, Jets pass through; Magnus6 also with its exact Jacobian below),
// and CVODE quadrature (CVodeQuadInit, error-controlled) on the CVODE path (double).
//
// Ownership: a PlanningProblem is a constant description shared by all threads; it shares the
// RobotModel (std::shared_ptr<const RobotModel>), so a problem and its copies keep it alive.
#pragma once

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/jet.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aerom/collision.hpp"
#include "aerom/cost/dynamics.hpp"
#include "aerom/integrators.hpp"

namespace aerom {

enum class NormKind { Paper, Smooth, Squared };
NormKind normFromName(const std::string& name);  // "paper" | "smooth" | "squared"
std::string normName(NormKind k);

/// 1 / sin(pi/360): the paper's weight, ~114.59, close to 1 / (0.5 deg in rad).
inline double paperAngleWeight() { return 1.0 / std::sin(M_PI / 360.0); }

/// ||x||_M for M = diag(w), see the header comment.
template <typename S>
S weightedNorm(const S* x, const double* w, int n, NormKind kind, double eps) {
  using std::sqrt;
  S sq = S(0);
  for (int i = 0; i < n; ++i) sq += (w[i] * x[i]) * (w[i] * x[i]);
  switch (kind) {
    case NormKind::Squared: return sq;
    case NormKind::Smooth: return sqrt(sq + S(eps * eps));
    case NormKind::Paper:
    default:
      if (sq == S(0)) return S(0) * sq;  // value 0, derivative 0 (a subgradient): no 0/0
      return sqrt(sq);
  }
}

struct QuadratureSettings {
  int panels = 20;  // composite Gauss-Legendre panels over [0, T]
  int points = 3;   // Gauss points per panel (1..5); 3 points: exact for degree 5 per panel
};

/// Composite Gauss-Legendre nodes and weights over [0, T].
void gaussLegendreNodes(double T, const QuadratureSettings& q, std::vector<double>& nodes,
                        std::vector<double>& weights);

/// The angle the base turns through over [0, T], int_0^T |w_0(t)| dt (rad): the length of its
/// attitude path. The attitude change, the angle of R0^T R(t), is the distance from the start on
/// SO(3), at most pi; this counts every turn (a base that spins 2.5 turns ends 180 deg away and has
/// turned 900 deg). w_0 is a function of q(t) and qdot(t) (zero momentum, Eq. 10), so it needs no
/// integration: composite Gauss-Legendre, 3 points on `panels` panels. |w_0| has a kink where the
/// base stops and turns back, where the rule is of second order. Zero for a fixed base.
double baseAngleTurned(const RobotModel& model, const BezierTrajectory<double>& trajectory, BaseMode mode,
                       int panels = 400);

struct JointLimits {
  Eigen::VectorXd q_min, q_max;  // rad
  Eigen::VectorXd qdot_max;      // rad/s (> 0)
  Eigen::VectorXd qddot_max;     // rad/s^2 (> 0)
  // Motor torque limits |tau_i(t)| <= torque_max_i (N m, > 0; +inf: none for that joint), on the
  // inverse dynamics of the motion (cost/dynamics.hpp). Empty: no torque limits. Imposed by the
  // refine at the torque's extrema (refine.hpp) and checked by torqueLimitExcess.
  Eigen::VectorXd torque_max;
  bool hasTorqueLimits() const { return torque_max.size() > 0 && torque_max.array().isFinite().any(); }
};

struct PlanningProblem {
  /// The problem shares the (constant) model: copies of a problem are independent values.
  PlanningProblem(std::shared_ptr<const RobotModel> model, BezierFormulation formulation, double T);
  /// Convenience: shares a copy of `model`.
  PlanningProblem(const RobotModel& model, BezierFormulation formulation, double T);

  const RobotModel& model() const { return *robot; }

  std::shared_ptr<const RobotModel> robot;    // never null
  BezierFormulation formulation;
  double T;                                   // s
  BaseMode mode = BaseMode::Free;
  // The gravity field (m/s^2, inertial frame) a fixed base's arm hangs in, for the joint torques
  // (dynamics.hpp); zero for a free base (validate).
  Vec3<double> gravity = Vec3<double>::Zero();
  BasePose<double> base_initial;              // pose at t = 0
  BasePose<double> base_reference;            // Gamma_1 reference
  std::optional<BasePose<double>> base_desired;   // dchi_b target (null: no base end condition)
  std::optional<Placement<double>> ee_desired;    // dchi_e target, inertial (null: none)
  Eigen::Matrix<double, 6, 1> M1;             // Gamma_1 weights [position; attitude]
  Eigen::VectorXd M2;                         // Gamma_2 weights (one per joint)
  std::optional<Eigen::VectorXd> q_reference; // Gamma_2 reference (default: q0, as Eq. 22)
  double gamma1_weight = 1.0, gamma2_weight = 1.0;  // Gamma = g1 Gamma_1 + g2 Gamma_2 (0 = off)
  NormKind norm = NormKind::Paper;
  double smooth_eps = 1e-6;
  JointLimits limits;
  // Default (the constructor): Magnus6 on 5 panels at 12 steps, the paper formulation 3 panels at 6.
  IntegratorSettings integrator;              // kind, CVODE tolerances; fixed-step: max step T / steps
  QuadratureSettings quadrature;
  // Collision avoidance (aerom/collision.hpp): every pair of `collision` keeps its signed distance
  // >= collision_margin (m, > 0) over the whole motion. Null: no collision constraint.
  std::shared_ptr<const CollisionModel> collision;
  double collision_margin = 0.02;

  int decisionSize() const { return formulation.decisionSize(); }
  /// `gravity` in the base frame B, in which the torques are computed (a fixed base keeps its
  /// initial attitude).
  Vec3<double> gravityInBase() const { return aerom::gravityInBase(base_initial, gravity); }
  /// Checks sizes and values; throws std::invalid_argument naming the field.
  void validate() const;
};

template <typename S>
struct CostTerms {
  S gamma1 = S(0), gamma2 = S(0);
  VecX<S> dq;                                     // q(T) - q^f, rad (zero with a free end)
  Eigen::Matrix<S, 6, 1> base_error;              // dchi_b (zero when no target)
  Eigen::Matrix<S, 6, 1> ee_error;                // dchi_e (zero when no target)
  // q, qdot, qddot hull violations (rad, rad/s, rad/s^2): zero certifies the limits; a positive
  // value does not mean the curve violates them (exactLimitViolation decides).
  Eigen::Matrix<S, 3, 1> limit_violation;
  BasePose<S> final_pose;
  // Fixed-step path: the base pose at every quadrature node (for the peak-disturbance constraints).
  std::vector<BasePose<S>> node_poses;
  // Per-node contributions (fixed-step path): weight * w_k * ||e(t_k)||, the Gamma_1 nodes, then the
  // Gamma_2 nodes (empty for a term whose weight is 0). They sum to gamma1 + gamma2.
  std::vector<S> node_terms;
  // The weighted error vectors behind them, sqrt(weight * w_k) * M e(t_k) (6 per Gamma_1 node, n per
  // Gamma_2 node): their sum of squares is Gamma in the squared norm, a true least-squares form.
  std::vector<S> node_residuals;
  S objective() const { return gamma1 + gamma2; }  // weights already applied
};

/// Eq. (19) at the exact extrema: per joint, the exact range of q and peaks of |qdot|, |qddot|
/// (bernsteinMax: certified to a few ulps), where they occur, and the margins to the limits
/// (limit - peak; negative = violated), in rad, rad/s, rad/s^2.
struct JointLimitMargins {
  int joint = 0;                        // 0-based
  Interval q, qdot, qddot;              // exact ranges; u locations in [0, 1]
  double margin_q_low = 0, margin_q_high = 0;  // q - q_min at the minimum, q_max - q at the maximum
  double margin_qdot = 0, margin_qddot = 0;    // qdot_max - max|qdot|, qddot_max - max|qddot|
  bool respected() const { return margin_q_low >= 0 && margin_q_high >= 0 && margin_qdot >= 0 && margin_qddot >= 0; }
};
struct LimitMargins {
  std::vector<JointLimitMargins> joints;
  double violation = 0;                 // sum of the exceedances of each side of each range (rad + rad/s
                                        // + rad/s^2), 0 if respected; the number exactLimitViolation gives
  bool respected() const { return violation == 0; }
};
LimitMargins exactLimitMargins(const BezierTrajectory<double>& trajectory, const JointLimits& limits);

/// LimitMargins::violation, fast: the hull certifies a joint's derivative
/// whose control points are within the limits, and the exact peak (bernsteinMax) is computed
/// only where the hull does not.
double exactLimitViolation(const BezierTrajectory<double>& trajectory, const JointLimits& limits);

/// Per joint, the peak |tau_i(t)| over [0, T] (N m) of the motion's inverse dynamics with its time:
/// torqueRanges over kTorquePeakSamples samples, every side polished (dynamics.hpp).
struct TorquePeak {
  double peak_abs = 0;  // N m
  double time = 0;      // s
};
constexpr int kTorquePeakSamples = 256;
std::vector<TorquePeak> torquePeaks(const RobotModel& model, const BezierTrajectory<double>& trajectory, BaseMode mode,
                                    const Vec3<double>& gravity = Vec3<double>::Zero());

/// Sum over joints of max(0, peak |tau_i| - torque_max_i) (N m); 0 without torque limits. The
/// second form takes peaks already computed (torquePeaks).
double torqueLimitExcess(const RobotModel& model, const BezierTrajectory<double>& trajectory, BaseMode mode,
                         const JointLimits& limits, const Vec3<double>& gravity = Vec3<double>::Zero());
double torqueLimitExcess(const std::vector<TorquePeak>& peaks, const JointLimits& limits);

/// The smallest signed distance of the problem's collision pairs over the given times, with the
/// base pose at each (inertial; used by obstacle pairs only), and where it is. Exact (FCL's value)
/// whenever it is below `exact_below` (m); beyond it, it may be a pair's bounding-sphere bound
/// (collision.hpp), which still decides every comparison with a margin <= exact_below. Pairs
/// whose bound exceeds the smallest exact distance found so far are not computed (they cannot be
/// the minimum): a first pass over every 32nd time finds a small one, and the pass over every
/// time bounds each pair also by its lower bound at the time before less how far its shapes have
/// moved since (DistanceAnchors, collision.hpp). Where the minimum is below
/// exact_below it is the least FCL distance over the times and pairs, at the earliest time and the
/// least pair index there. Without a collision model: distance +inf, pair -1.
struct Clearance {
  double distance = std::numeric_limits<double>::infinity();  // m
  int pair = -1;                                               // index into collision->pairs()
  double time = 0;                                             // s
};
Clearance minimumClearance(const PlanningProblem& problem, const BezierTrajectory<double>& trajectory,
                           const std::vector<double>& times, const std::vector<BasePose<double>>& poses,
                           double exact_below = std::numeric_limits<double>::infinity());
/// The independent collision check of a plan (docs/collision.md): minimumClearance at
/// referenceClearanceTimes(T), every kReferenceClearanceStep (1 ms; at most
/// kMaxReferenceClearanceSamples samples, beyond T = 200 s the step grows), with the base pose
/// from the reference integration (referenceIntegratorSettings: CVODE Adams, rtol 1e-12) at every
/// sample (the initial pose where no pair depends on it: no obstacle, or a fixed base). The
/// refine's accuracy check and the plan report both use it.
constexpr double kReferenceClearanceStep = 1e-3;        // s
constexpr int kMaxReferenceClearanceSamples = 200001;
std::vector<double> referenceClearanceTimes(double T);
Clearance referenceClearance(const PlanningProblem& problem, const Eigen::VectorXd& x);
/// T_I,B as a Placement (R from the normalized attitude).
Placement<double> basePlacement(const BasePose<double>& pose);

/// All terms on the fixed-step path (problem.integrator.kind a fixed-step method: rk4, lie, magnus4, magnus6). Templated:
/// S = double or ceres::Jet; `model` is problem.model() cast to S.
template <typename S>
CostTerms<S> evaluateCostTerms(const PlanningProblem& problem, const RobotModelTpl<S>& model, const S* x);

/// All terms in double on the path problem.integrator.kind selects (CVODE: quadratures by
/// CVodeQuadInit, pose by CVODE; fixed-step: as above).
CostTerms<double> evaluateCostTerms(const PlanningProblem& problem, const double* x);

extern template CostTerms<double> evaluateCostTerms<double>(const PlanningProblem&, const RobotModelTpl<double>&,
                                                            const double*);
using CostJet = ceres::Jet<double, 4>;  // the stride of ceres::DynamicAutoDiffCostFunction used here
extern template CostTerms<CostJet> evaluateCostTerms<CostJet>(const PlanningProblem&, const RobotModelTpl<CostJet>&,
                                                              const CostJet*);

/// Exact first derivatives with respect to x of what evaluateCostTerms computes on the Magnus6
/// path, by tangent propagation through the discrete method: per step, the Jacobian of the base
/// angular velocity with respect to (q, qdot) at the three Gauss points (closed form in double:
/// W(q) = -[H_b^{-1} H_bm]_w and computeBaseTwistDerivative) chained with the decision basis, the Jacobian of the Magnus6 exponent
/// (ceres::Jet over its 9 inputs), and the SO(3) composition
///     R_{k+1} = R_k Exp(psi_k):   Theta_{k+1} = Exp(psi_k)^T Theta_k + J_r(psi_k) dpsi_k/dx,
/// with Theta = dtheta/dx for right perturbations R Exp(dtheta) (3 x nx); positions from the CoM
/// invariant, dp = R [rho_g]x Theta - R drho_g/dq dq/dx; rotation errors log(R_a^T R) move by
/// J_r^{-1}(log) Theta. Its cost does not grow with the number of control points beyond the
/// 3 x nx products, unlike forward-mode Jets over x. The end-effector error at T,
/// p_e = p_b + R_b t_e(q), R_e = R_b R_be(q), moves by dp_e = dp_b - R_b [t_e]x Theta + R_b J_v dq and
/// (right perturbation) R_be^T (Theta + J_w dq), with [J_v; J_w] = J_m (kinematics.hpp).
/// Requires problem.integrator.kind == Magnus6 (throws std::invalid_argument).
struct CostJacobians {
  CostTerms<double> terms;
  Eigen::RowVectorXd objective;               // d Gamma / dx (weights and norm applied)
  Eigen::MatrixXd dq;                         // n x nx
  Eigen::MatrixXd base_error;                 // 6 x nx (zero without base_desired)
  Eigen::MatrixXd ee_error;                   // 6 x nx (zero without ee_desired)
  std::vector<Vec3<double>> node_rotation;    // log(R(0)^T R(t_k)) at the quadrature nodes (rad)
  std::vector<Eigen::MatrixXd> node_rotation_jacobian;  // 3 x nx each
};
CostJacobians evaluateCostJacobians(const PlanningProblem& problem, const double* x);
/// The same, given the terms at x that evaluateCostTerms<double>(problem, problem.model(), x) returned
/// (an optimizer that evaluated x for its values first, as SLSQP's line search does where it
/// backtracks): they become CostJacobians::terms and are not computed again, which saves a plain
/// evaluation per Jacobian. Only their node count is checked (std::invalid_argument): terms of
/// another x give a wrong result.
CostJacobians evaluateCostJacobians(const PlanningProblem& problem, const double* x, CostTerms<double> terms_at_x);
bool costJacobiansAvailable(const PlanningProblem& problem);

/// The base pose at each of the increasing `times` in [0, T] by the same Magnus6 steps (landing on
/// every time, steps of at most T / integrator.steps), with its derivatives with respect to x:
/// `attitude` = Theta (3 x nx, right perturbations R Exp(dtheta)) and `position` = d p_B / dx
/// (3 x nx, inertial) from the CoM invariant p_B = r_g - R rho_g(q), as evaluateCostJacobians.
/// Requires problem.integrator.kind == Magnus6 (throws std::invalid_argument).
struct BasePoseJacobian {
  BasePose<double> pose;
  Eigen::MatrixXd attitude, position;
};
std::vector<BasePoseJacobian> basePoseJacobians(const PlanningProblem& problem, const double* x,
                                                const std::vector<double>& times);

// ---- Ceres functors: one parameter block, the decision vector (size problem.decisionSize()). ----
// Use with ceres::DynamicAutoDiffCostFunction<F, 4>; makeCostFunction below does the wiring.

/// Shared plumbing: the problem and the model cast to each scalar the functors run with.
class CostFunctorBase {
 public:
  explicit CostFunctorBase(const PlanningProblem& p)
      : problem_(p), model_jet_(p.model().template cast<CostJet>()) {}

 protected:
  template <typename T>
  CostTerms<T> terms(T const* const* x) const {
    if constexpr (std::is_same_v<T, double>)
      return evaluateCostTerms<double>(problem_, problem_.model(), x[0]);
    else
      return evaluateCostTerms<T>(problem_, model_jet_, x[0]);
  }
  const PlanningProblem& problem_;
  RobotModelTpl<CostJet> model_jet_;
};

struct Gamma1Functor : CostFunctorBase {
  using CostFunctorBase::CostFunctorBase;
  static int residuals(const PlanningProblem&) { return 1; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    r[0] = terms(x).gamma1;
    return true;
  }
};
struct Gamma2Functor : CostFunctorBase {
  using CostFunctorBase::CostFunctorBase;
  static int residuals(const PlanningProblem&) { return 1; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    r[0] = terms(x).gamma2;
    return true;
  }
};
struct JointEndResidualFunctor : CostFunctorBase {  // dq, rad
  using CostFunctorBase::CostFunctorBase;
  static int residuals(const PlanningProblem& p) { return p.model().nq(); }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const auto t = terms(x);
    for (int i = 0; i < t.dq.size(); ++i) r[i] = t.dq[i];
    return true;
  }
};
struct BaseEndResidualFunctor : CostFunctorBase {  // dchi_b, [m; rad]
  using CostFunctorBase::CostFunctorBase;
  static int residuals(const PlanningProblem&) { return 6; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const auto t = terms(x);
    for (int i = 0; i < 6; ++i) r[i] = t.base_error[i];
    return true;
  }
};
struct EndEffectorResidualFunctor : CostFunctorBase {  // dchi_e, [m; rad]
  using CostFunctorBase::CostFunctorBase;
  static int residuals(const PlanningProblem&) { return 6; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const auto t = terms(x);
    for (int i = 0; i < 6; ++i) r[i] = t.ee_error[i];
    return true;
  }
};
struct LimitViolationFunctor : CostFunctorBase {  // hull violations of q, qdot, qddot
  using CostFunctorBase::CostFunctorBase;
  static int residuals(const PlanningProblem&) { return 3; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const auto t = terms(x);
    for (int i = 0; i < 3; ++i) r[i] = t.limit_violation[i];
    return true;
  }
};

/// A ceres::CostFunction for functor F (one of the above), autodiff with the CostJet stride.
/// The problem must outlive it.
template <typename F>
ceres::CostFunction* makeCostFunction(const PlanningProblem& problem) {
  auto* cf = new ceres::DynamicAutoDiffCostFunction<F, 4>(new F(problem));
  cf->AddParameterBlock(problem.decisionSize());
  cf->SetNumResiduals(F::residuals(problem));
  return cf;
}

// ---- The fitness of the global search (double). ----

// How objective and violation are ranked (penalty sum or feasibility rules) is the search's
// ScoreOrder (search.hpp), the one place that decides it.
struct FitnessSettings {
  // Violation v = w_dq ||dq||_deg + w_base_angle ||dchi_b attitude||_deg + w_base_position ||dchi_b position||_m
  //             + w_ee_angle ||dchi_e attitude||_deg + w_ee_position ||dchi_e position||_m
  //             + w_limits (sum of the exceedances of the exact extrema, exactLimitViolation)
  //             + w_collision max(0, margin - the smallest distance at the quadrature nodes) (m)
  double w_dq = 100.0, w_base_angle = 100.0, w_base_position = 100.0;
  double w_ee_angle = 0.0, w_ee_position = 0.0, w_limits = 1000.0, w_collision = 1000.0;
};

struct Fitness {
  double objective = 0;  // Gamma
  double violation = 0;  // v >= 0
};

Fitness evaluateFitness(const PlanningProblem& problem, const FitnessSettings& settings, const double* x);

}  // namespace aerom
