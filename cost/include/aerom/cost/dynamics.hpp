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
// du/dt|_B + w0 x u. The rates d/dt|_B come from a dual number in time, q -> q + eps qdot,
// qdot -> qdot + eps qddot (exact: no differencing). The base twist (v0, w0) is the zero-momentum
// one (baseTwist) for a free base, zero for a fixed one (then the mount takes the reaction and tau
// is the fixed-base inverse dynamics).
//
// Check: the motors' power tau . qdot equals the rate of change of the system's kinetic energy
// K = 1/2 sum_i (m_i |v_i|^2 + Omega_i . I_i Omega_i), base included (no other force does work:
// zero external wrench, or a mount that does not move). Both are returned.
//
// Units: N m (revolute joints), W, J. Owns nothing; the model is read by const reference.
#pragma once

#include "aerom/kinematics.hpp"

namespace aerom {

struct JointTorques {
  VecX<double> tau;             // N m, one per joint
  double power = 0;             // tau . qdot (W)
  double kinetic_energy = 0;    // K (J)
  double kinetic_energy_rate = 0;  // dK/dt (W): equals power to rounding
  Vec3<double> momentum_rate = Vec3<double>::Zero();  // d/dt of the total linear momentum, in B (0 for a free base)
};

/// The joint torques at (q, qdot, qddot) (rad, rad/s, rad/s^2). Throws std::invalid_argument on
/// sizes that are not the model's nq.
JointTorques jointTorques(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                          const VecX<double>& qddot, BaseMode mode = BaseMode::Free);

}  // namespace aerom
