// aerom/cost/dynamics.hpp: the joint torques a planned motion asks of the arm's motors
// (free-floating inverse dynamics), and the energy balance that checks them.
//
// With no external force on the system (the uncontrolled UAV of the paper: no thrust, no gravity)
// the motor of joint j drives everything beyond it, so its torque is the rate of change of that
// subtree's angular momentum about the joint axis. Summing the Newton-Euler equations of the bodies
// i = j..n (link i beyond joint j):
//    tau_j = k_j . sum_{i >= j} [ (rho_i - p_j) x m_i a_i + dL_i/dt ],      L_i = I_i Omega_i,
// with k_j, p_j the joint's axis and origin, rho_i the CoM, a_i its absolute acceleration, Omega_i
// the absolute angular velocity and I_i the inertia about the CoM; the joint's constraint wrench
// has no moment about its own axis. The sum holds about any point, fixed or moving.
//
// Frames and rates: everything is written in the base frame B (kinematics.hpp), which turns with
// the base's angular velocity w0, so the inertial rate of a vector u written in B is
// du/dt|_B + w0 x u. The rates d/dt|_B are in closed form, recursively out along the chain: body b
// moves relative to B with the velocity field v(x) = wr_b x x + s_b (wr_b = sum_{j<b} k_j qdot_j,
// s_b = sum_{j<b} qdot_j p_j x k_j), whose rate is dv(x) = dwr_b x x + wr_b x v(x) + ds_b, with
// dwr_b and ds_b accumulated from qddot, dk_j = wr_j x k_j and dp_j = v_j(p_j); an inertia turns
// as dI = [wr]x I - I [wr]x. The base twist (v0, w0) is the zero-momentum one (baseTwist) for a
// free base, zero for a fixed one (then the mount takes the reaction and tau is the fixed-base
// inverse dynamics); the base's acceleration is the one that keeps the momentum's rate zero,
// H_b [dv0; dw0] = -(the rate of the momentum with the base's acceleration held at zero). No time
// differencing and no nested dual numbers, so the same code runs on Jets over the motion
// (jointTorqueJacobians). O(n) per time point.
//
// Gravity (fixed base only): a base held by a hovering UAV's thrust leaves the arm's weight to its
// motors. With the field g (m/s^2, written in B, which does not turn then) every body's m_i a_i
// becomes m_i (a_i - g) in the sums above. A free base takes no gravity argument: a system falling
// freely in a uniform field has the internal torques it has without one (every body accelerates
// alike), so the paper's model is exact there, and a nonzero g with a free base is refused.
//
// Check: the motors' power tau . qdot equals the rate of change of the system's energy, kinetic
// K = 1/2 sum_i (m_i |v_i|^2 + Omega_i . I_i Omega_i), base included, plus potential
// V = -sum_i m_i g . rho_i (no other force does work: zero external wrench, or a mount that does
// not move). Both are returned; dK/dt and dV/dt come from a dual number in time through K and V
// (q -> q + eps qdot, qdot -> qdot + eps qddot), independently of the closed-form rates above, so
// the balance checks them.
//
// Extrema over time (torqueRanges): tau_i(t) of a Bezier motion is smooth but not a polynomial, so
// its extrema over [t0, t1] are found by sampling and then polishing the bracket of every sample
// that is a local extremum of the samples with Brent's method (polishSampledMinima,
// cost/sampled_minimum.hpp); the reported extremum is never below any sample. The refine's torque
// limits and the report use it.
//
// Units: N m (revolute joints), W, J, s. Owns nothing; the model is read by const reference.
#pragma once

#include <vector>

#include "aerom/integrators/base_pose.hpp"
#include "aerom/integrators/bezier.hpp"
#include "aerom/kinematics.hpp"

namespace aerom {

struct JointTorques {
  VecX<double> tau;             // N m, one per joint
  double power = 0;             // tau . qdot (W)
  double kinetic_energy = 0;    // K (J)
  double kinetic_energy_rate = 0;  // dK/dt (W)
  double potential_energy_rate = 0;  // dV/dt (W; 0 without gravity): power = dK/dt + dV/dt to rounding
  Vec3<double> momentum_rate = Vec3<double>::Zero();  // d/dt of the total linear momentum, in B (0 for a free base)
};

/// The joint torques at (q, qdot, qddot) (rad, rad/s, rad/s^2), in the gravity field `gravity`
/// (m/s^2, in B; zero unless mode is Fixed). Throws std::invalid_argument on sizes that are not the
/// model's nq, and on a gravity that is not finite or is nonzero with a free base (checkGravity).
JointTorques jointTorques(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                          const VecX<double>& qddot, BaseMode mode = BaseMode::Free,
                          const Vec3<double>& gravity = Vec3<double>::Zero());

/// The gravity field `gravity` (m/s^2, inertial) written in the base frame B of a fixed base at
/// `base` (its attitude, which it keeps): R^T g, what the functions here take.
inline Vec3<double> gravityInBase(const BasePose<double>& base, const Vec3<double>& gravity) {
  return base.attitude.normalized().toRotationMatrix().transpose() * gravity;
}

/// Why a free base takes no gravity (the messages that refuse one say it).
inline constexpr const char* kFreeBaseGravityReason =
    "a free base falls freely, and a uniform field then changes no joint torque";
/// The check every function here makes of its gravity argument (message names `who`).
void checkGravity(BaseMode mode, const Vec3<double>& gravity, const char* who);

/// tau and its partial derivatives (n x n each: row i is tau_i, column j the joint) at
/// (q, qdot, qddot). tau is linear in qddot, so tau_qddot is the motion's reduced inertia matrix.
struct JointTorqueJacobians {
  VecX<double> tau;                            // N m
  Eigen::MatrixXd tau_q, tau_qdot, tau_qddot;  // N m / rad, N m s / rad, N m s^2 / rad
};
JointTorqueJacobians jointTorqueJacobians(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                                          const VecX<double>& qddot, BaseMode mode = BaseMode::Free,
                                          const Vec3<double>& gravity = Vec3<double>::Zero());

/// One joint's torque extrema over a time interval, with the times they occur (s).
struct TorqueRange {
  double lo = 0, hi = 0;      // N m
  double t_lo = 0, t_hi = 0;  // s
};

/// Per joint, min and max of tau_i(t) over t in [t0, t1] (0 <= t0 < t1 <= T): `samples` + 1
/// equally spaced samples (>= 2), then Brent on the bracket of every sample that is a local
/// extremum of the samples on its side with |value| at least polish_above[i] (N m; empty: every
/// one is polished), the best of them kept. An unpolished side is the best sample: cheap where
/// the value is far from any limit it is compared with.
std::vector<TorqueRange> torqueRanges(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                      BaseMode mode, double t0, double t1, int samples,
                                      const std::vector<double>& polish_above = {},
                                      const Vec3<double>& gravity = Vec3<double>::Zero());

}  // namespace aerom
