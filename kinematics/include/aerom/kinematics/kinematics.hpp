// aerom/kinematics/kinematics.hpp: free-floating kinematics of an AEROM (paper Section 2).
//
// What it computes, all in the base frame B (origin at the base CoM; see robot_model.hpp):
//  - forwardKinematics: every link placement T_B,i, joint axes k_i, joint origins p_i, body CoMs
//    rho_i, body inertias I_i (about their CoM, in B axes), the system CoM rho_g, the end-effector
//    placement T_B,e; bodyPlacements: the same without the inertias.
//  - computeMomentumMatrices: with M the total mass and J_Ti, J_Ri the linear/angular Jacobians of
//    body i's CoM with the base fixed, the total momentum about the base CoM, in B, is
//        [P; L] = H_b [v_0; w_0] + H_bm qdot,
//        H_b  = [[M E3, -M [rho_g]x], [M [rho_g]x, H_w]],   H_w = sum_i (I_i - m_i [rho_i]x^2),
//        H_bm = [[sum_i m_i J_Ti], [sum_i (I_i J_Ri + m_i [rho_i]x J_Ti)]]    (sums over 0..n)
//    (Umetani & Yoshida 1989). v_0 is the inertial velocity of the base CoM and w_0 the inertial
//    angular velocity of the base, both expressed in B (body twist).
//  - baseTwist: zero momentum (paper Eq. 9 with C = 0) gives [v_0; w_0] = -H_b^{-1} H_bm qdot
//    (paper Eq. 10; the text after Eq. 9 and Eq. 15 drop the minus sign). It is evaluated in O(n)
//    without forming H_b: with P_q, L_q the momentum of the joint motion alone,
//        (sum_i I_i - m_i [rho_i - rho_g]x^2) w_0 = [rho_g]x P_q - L_q,   v_0 = [rho_g]x w_0 - P_q/M,
//    which is the same solution (block elimination of H_b; the 3x3 matrix is the system inertia
//    about its CoM, positive definite for any physical robot). BaseMode::Fixed (paper case 1) gives
//    the zero twist.
//  - computeBaseTwistDerivative: d[v_0; w_0]/dq at fixed qdot (6 x n, data.dtwist_dq), in closed
//    form. Zero momentum h(q, xi, qdot) = H_b xi + H_bm qdot = 0 with xi = [v_0; w_0] gives
//    d xi/dq_j = -H_b^{-1} dh/dq_j at fixed velocities. Moving q_j turns the bodies beyond joint j
//    rigidly about the joint line (p_j, a_j): for such a body b a point moves by
//    a_j x (x - p_j), a direction by a_j x d, the inertia by [a_j]x I - I [a_j]x, and the part of
//    the link's joint-induced twist (w_b, s_b) (velocity field w_b x x + s_b, w_b = sum a_k qd_k,
//    s_b = sum qd_k p_k x a_k over the joints before b) owed to the joints after j by the Lie
//    bracket with (a_j, p_j x a_j). Summing the change of each body's momentum gives dh/dq_j in
//    O(n^2), in double (tested against Jets).
//  - computeEndEffectorJacobians: chi_e_dot = [v_e; w_e] = J_b [v_0; w_0] + J_m qdot (Eq. 7), in B.
//  - computeGeneralizedJacobian: J_g = J_m - J_b H_b^{-1} H_bm (Eq. 10).
//
// Usage: one constant RobotModelTpl<S> shared by all threads, one KinematicsDataTpl<S> per thread,
// built once from the model; the algorithms then allocate nothing. All functions are templated on
// the scalar so the same code runs with double and ceres::Jet. Call forwardKinematics before the
// matrix functions (baseTwist calls it itself).
#pragma once

#include <Eigen/LU>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/kinematics/robot_model.hpp"

namespace aerom {

/// Whether the base is free (momentum conserved, paper case 2/3) or held fixed (case 1).
enum class BaseMode { Free, Fixed };
/// The names case files, trajectory files and the command line give the modes: "free", "fixed".
inline const char* baseModeName(BaseMode m) { return m == BaseMode::Fixed ? "fixed" : "free"; }
/// The mode of a name baseModeName gives; std::invalid_argument for any other.
inline BaseMode baseModeFromName(const std::string& name) {
  if (name == "free") return BaseMode::Free;
  if (name == "fixed") return BaseMode::Fixed;
  throw std::invalid_argument("base mode: expected \"free\" or \"fixed\", got \"" + name + "\"");
}

/// Body twist of the base, both parts in the base frame B.
template <typename S>
struct BaseTwist {
  Vec3<S> angular = Vec3<S>::Zero();  // w_0, rad/s
  Vec3<S> linear = Vec3<S>::Zero();   // v_0, velocity of the base CoM, m/s
};

template <typename S>
struct KinematicsDataTpl {
  explicit KinematicsDataTpl(int nq)
      : link(nq + 1),
        axis(3, nq),
        joint_origin(3, nq),
        com(3, nq + 1),
        inertia(nq + 1),
        Hbm(6, nq),
        dtwist_dq(6, nq),
        joint_twist_angular(nq + 1),
        joint_twist_linear(nq + 1),
        Jm(6, nq),
        Jg(6, nq) {}
  template <typename M>
  explicit KinematicsDataTpl(const M& model) : KinematicsDataTpl(model.nq()) {}

  // forwardKinematics
  std::vector<Placement<S>> link;  // [0] = base (identity), [i] = T_B,i
  Mat3X<S> axis;                   // k_i, unit joint axes in B
  Mat3X<S> joint_origin;           // p_i, joint origins in B (m)
  Mat3X<S> com;                    // rho_i, body CoMs in B (m); column 0 = base = 0
  std::vector<Mat3<S>> inertia;    // I_i about the body CoM, B axes (kg m^2)
  Vec3<S> system_com = Vec3<S>::Zero();  // rho_g (m)
  S total_mass = S(0);
  Placement<S> end_effector;       // T_B,e
  // computeMomentumMatrices
  Mat6<S> Hb = Mat6<S>::Zero();
  Mat6X<S> Hbm;
  // computeBaseTwistDerivative: rows [v_0; w_0], columns q_j
  Mat6X<S> dtwist_dq;
  Eigen::PartialPivLU<Mat6<S>> Hb_lu;  // the LU of H_b it solves with (callers may solve with it too)
  std::vector<Vec3<S>> joint_twist_angular, joint_twist_linear;  // its workspace (n + 1 bodies)
  // computeEndEffectorJacobians
  Mat6<S> Jb = Mat6<S>::Zero();
  Mat6X<S> Jm;
  // computeGeneralizedJacobian
  Mat6X<S> Jg;
};

using KinematicsData = KinematicsDataTpl<double>;

namespace detail {

/// The index k of a coordinate axis (axis = +-e_k exactly), or -1 for a general axis.
inline int coordinateAxisIndex(const Vec3<double>& axis) {
  if (axis.x() == 0.0 && axis.y() == 0.0) return 2;
  if (axis.y() == 0.0 && axis.z() == 0.0) return 0;
  if (axis.z() == 0.0 && axis.x() == 0.0) return 1;
  return -1;
}

/// R_child = R_joint * Rot(axis, angle) and the joint axis in the parent's axes, R_joint * axis.
/// Rot is Rodrigues' matrix (rotationAboutAxis) either way. For a coordinate axis e_k (most
/// URDF joints), Rot's row and column k are zero off the diagonal, exactly; the product then
/// skips those terms, which leaves every sum unchanged (adding exact zeros is exact) at 12
/// multiplications instead of 27, and R_joint * axis is column k of R_joint times +-1.
template <typename S, typename OutAxis>
void rotateAboutJointAxis(const Mat3<S>& R_joint, const Vec3<double>& axis, const S& angle, Mat3<S>& R_child,
                          OutAxis&& axis_out) {
  const Mat3<S> rot = rotationAboutAxis<S, double>(axis, angle);
  const int k = coordinateAxisIndex(axis);
  if (k < 0) {
    R_child.noalias() = R_joint * rot;
    axis_out = R_joint * axis.template cast<S>();
    return;
  }
  const int a = (k + 1) % 3, b = (k + 2) % 3;
  const int lo = std::min(a, b), hi = std::max(a, b);  // the dense product's order of terms
  R_child.col(k) = R_joint.col(k) * rot(k, k);
  R_child.col(a) = R_joint.col(lo) * rot(lo, a) + R_joint.col(hi) * rot(hi, a);
  R_child.col(b) = R_joint.col(lo) * rot(lo, b) + R_joint.col(hi) * rot(hi, b);
  axis_out = R_joint.col(k) * S(axis[k]);
}

/// R I R^T, summed in the order Eigen 3.4's expression (R * I) * R^T sums (its 3-term coefficient
/// sums associate as a0 + (a1 + a2)), without the per-coefficient calls that expression compiles to.
template <typename S>
void rotateInertia(const Mat3<S>& R, const Mat3<S>& I, Mat3<S>& out) {
  const Mat3<S> RI = R * I;
  for (int j = 0; j < 3; ++j)  // column by column, so that Eigen vectorizes each sum in this order
    out.col(j) = RI.col(0) * R(j, 0) + (RI.col(1) * R(j, 1) + RI.col(2) * R(j, 2));
}

/// [a]x I - I [a]x (how an inertia changes as its body turns about a), by cross products: column j
/// of [a]x I is a x I_:j and row i of I [a]x is I_i: x a, each entry the same two products the
/// dense products sum (the third term is an exact zero), so the same bits at fewer operations.
template <typename S>
Mat3<S> skewCommutator(const Vec3<S>& a, const Mat3<S>& I) {
  Mat3<S> c;
  for (int j = 0; j < 3; ++j) c.col(j) = a.cross(Vec3<S>(I.col(j)));
  for (int i = 0; i < 3; ++i) c.row(i) -= Vec3<S>(I.row(i).transpose()).cross(a).transpose();
  return c;
}

/// forwardKinematics' recursion; the body inertias only when kInertias (bodyPlacements leaves them).
template <bool kInertias, typename S, typename Q>
void placeBodies(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data, const Eigen::MatrixBase<Q>& q,
                 const char* caller) {
  const int n = model.nq();
  if (q.size() != n || static_cast<int>(data.link.size()) != n + 1)
    throw std::invalid_argument(std::string(caller) + ": q and the data must have the model's nq joints");
  data.link[0] = Placement<S>::Identity();
  data.com.col(0).setZero();
  if constexpr (kInertias) data.inertia[0] = model.base.inertia;
  S mass = model.base.mass;
  Vec3<S> first_moment = Vec3<S>::Zero();
  for (int i = 0; i < n; ++i) {
    const auto& joint = model.joints[i];
    const Placement<S> joint_frame = data.link[i] * joint.parent_to_joint;
    Placement<S>& link = data.link[i + 1];
    link.t = joint_frame.t;
    rotateAboutJointAxis(joint_frame.R, joint.axis, S(q[i]), link.R, data.axis.col(i));
    data.joint_origin.col(i) = joint_frame.t;
    const auto& body = model.links[i];
    const Placement<S>& T = data.link[i + 1];
    data.com.col(i + 1) = T.act(body.com);
    if constexpr (kInertias) rotateInertia(T.R, body.inertia, data.inertia[i + 1]);
    mass += body.mass;
    first_moment += body.mass * data.com.col(i + 1);
  }
  data.total_mass = mass;
  data.system_com = first_moment / mass;
  data.end_effector = data.link[model.endEffectorBody()] * model.link_to_end_effector;
}
}  // namespace detail

/// Placements, axes, CoMs and inertias of every body for joint angles q (rad).
template <typename S, typename Q>
void forwardKinematics(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data,
                       const Eigen::MatrixBase<Q>& q) {
  detail::placeBodies<true>(model, data, q, "forwardKinematics");
}

/// forwardKinematics without the body inertias (data.inertia is left as it was): the placements,
/// axes, joint origins, CoMs, the system CoM rho_g and the end effector, the same numbers at about
/// 4/5 of the work (for the base position from the CoM invariant and the end-effector pose).
template <typename S, typename Q>
void bodyPlacements(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data, const Eigen::MatrixBase<Q>& q) {
  detail::placeBodies<false>(model, data, q, "bodyPlacements");
}

/// J_Ti (3 x n) and J_Ri (3 x n) of body i (0 = base, whose Jacobians are zero), base fixed.
/// Requires forwardKinematics.
template <typename S, typename JT, typename JR>
void bodyJacobians(const KinematicsDataTpl<S>& data, int body, Eigen::MatrixBase<JT>& J_T,
                   Eigen::MatrixBase<JR>& J_R) {
  J_T.setZero();
  J_R.setZero();
  for (int k = 0; k < body; ++k) {
    J_R.col(k) = data.axis.col(k);
    J_T.col(k) = data.axis.col(k).cross(Vec3<S>(data.com.col(body) - data.joint_origin.col(k)));
  }
}

/// H_b and H_bm (see the header comment). Requires forwardKinematics.
template <typename S>
void computeMomentumMatrices(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data) {
  const int n = model.nq();
  const S M = data.total_mass;
  Mat3<S> Hw = data.inertia[0];
  data.Hbm.setZero();
  for (int i = 1; i <= n; ++i) {
    const S m = model.links[i - 1].mass;
    const Vec3<S> rho = data.com.col(i);
    Hw += data.inertia[i] - scaledSkewSquared<S>(m, rho);
    for (int k = 0; k < i; ++k) {
      const Vec3<S> jt = data.axis.col(k).cross(Vec3<S>(rho - data.joint_origin.col(k)));
      data.Hbm.template block<3, 1>(0, k) += m * jt;
      data.Hbm.template block<3, 1>(3, k) += data.inertia[i] * data.axis.col(k) + m * rho.cross(jt);
    }
  }
  const Mat3<S> gx = skew<S>(data.system_com);
  data.Hb.template block<3, 3>(0, 0) = M * Mat3<S>::Identity();
  data.Hb.template block<3, 3>(0, 3) = -M * gx;
  data.Hb.template block<3, 3>(3, 0) = M * gx;
  data.Hb.template block<3, 3>(3, 3) = Hw;
}

/// Base body twist from momentum conservation (zero momentum), or zero for BaseMode::Fixed.
/// Runs forwardKinematics(q) itself. O(n), no allocation.
template <typename S, typename Q, typename QD>
BaseTwist<S> baseTwist(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data,
                       const Eigen::MatrixBase<Q>& q, const Eigen::MatrixBase<QD>& qdot,
                       BaseMode mode = BaseMode::Free) {
  if (qdot.size() != model.nq()) throw std::invalid_argument("baseTwist: qdot must have nq entries");
  forwardKinematics(model, data, q);
  BaseTwist<S> twist;
  if (mode == BaseMode::Fixed) return twist;
  const int n = model.nq();
  // Velocities of each body from the joint motion alone (base held still), recursively.
  Vec3<S> w = Vec3<S>::Zero();         // angular velocity of the current link
  Vec3<S> v_origin = Vec3<S>::Zero();  // velocity of the current link's frame origin
  Vec3<S> p_prev = Vec3<S>::Zero();
  Vec3<S> P = Vec3<S>::Zero(), L = Vec3<S>::Zero();
  Mat3<S> I_sys = data.inertia[0];
  const Vec3<S> rho_g = data.system_com;
  I_sys -= scaledSkewSquared<S>(model.base.mass, Vec3<S>(-rho_g));
  for (int i = 0; i < n; ++i) {
    const Vec3<S> p = data.joint_origin.col(i);
    v_origin += w.cross(Vec3<S>(p - p_prev));
    w += data.axis.col(i) * S(qdot[i]);
    p_prev = p;
    const Vec3<S> rho = data.com.col(i + 1);
    const Vec3<S> v_com = v_origin + w.cross(Vec3<S>(rho - p));
    const S m = model.links[i].mass;
    P += m * v_com;
    L += data.inertia[i + 1] * w + m * rho.cross(v_com);
    I_sys += data.inertia[i + 1] - scaledSkewSquared<S>(m, Vec3<S>(rho - rho_g));
  }
  const Vec3<S> rhs = rho_g.cross(P) - L;
  twist.angular = I_sys.inverse() * rhs;
  twist.linear = rho_g.cross(twist.angular) - P / data.total_mass;
  return twist;
}

/// d[v_0; w_0]/dq at fixed qdot (see the header comment), into data.dtwist_dq, and the LU of H_b
/// into data.Hb_lu; dtwist_dq zero (and Hb_lu untouched) for BaseMode::Fixed. Requires
/// forwardKinematics(q) and computeMomentumMatrices at the same q.
template <typename S, typename QD>
void computeBaseTwistDerivative(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data,
                                const Eigen::MatrixBase<QD>& qdot, BaseMode mode = BaseMode::Free) {
  const int n = model.nq();
  if (qdot.size() != n) throw std::invalid_argument("computeBaseTwistDerivative: qdot must have nq entries");
  data.dtwist_dq.setZero();
  if (mode == BaseMode::Fixed) return;
  data.Hb_lu.compute(data.Hb);
  const Eigen::PartialPivLU<Mat6<S>>& lu = data.Hb_lu;
  Eigen::Matrix<S, 6, 1> xi = -lu.solve(data.Hbm * qdot.template cast<S>());
  const Vec3<S> v0 = xi.template head<3>(), w0 = xi.template tail<3>();
  // Joint-induced twists of each body b = 1..n: (w[b], s[b]).
  std::vector<Vec3<S>>& w = data.joint_twist_angular;
  std::vector<Vec3<S>>& sv = data.joint_twist_linear;
  w[0].setZero();
  sv[0].setZero();
  for (int b = 1; b <= n; ++b) {
    const Vec3<S> a = data.axis.col(b - 1), p = data.joint_origin.col(b - 1);
    w[b] = w[b - 1] + a * S(qdot[b - 1]);
    sv[b] = sv[b - 1] + p.cross(a) * S(qdot[b - 1]);
  }
  for (int j = 0; j < n; ++j) {
    const Vec3<S> a = data.axis.col(j), p = data.joint_origin.col(j);
    const Vec3<S> pa = p.cross(a);
    Vec3<S> dP = Vec3<S>::Zero(), dL = Vec3<S>::Zero();
    for (int b = j + 1; b <= n; ++b) {
      const S m = model.links[b - 1].mass;
      const Vec3<S> rho = data.com.col(b);
      const Mat3<S>& I = data.inertia[b];
      const Vec3<S> dw_rel = w[b] - w[j + 1], ds_rel = sv[b] - sv[j + 1];
      const Vec3<S> drho = a.cross(Vec3<S>(rho - p));
      const Vec3<S> dw = a.cross(dw_rel);
      const Vec3<S> ds = a.cross(ds_rel) + pa.cross(dw_rel);
      const Vec3<S> vb = w[b].cross(rho) + sv[b];
      const Vec3<S> dv = dw.cross(rho) + w[b].cross(drho) + ds;
      const Vec3<S> V = v0 + w0.cross(rho) + vb;
      const Vec3<S> dV = w0.cross(drho) + dv;
      const Vec3<S> omega = w0 + w[b];
      dP += m * dV;
      dL += detail::skewCommutator(a, I) * omega + I * dw + m * (drho.cross(V) + rho.cross(dV));
    }
    Eigen::Matrix<S, 6, 1> dh;
    dh << dP, dL;
    data.dtwist_dq.col(j) = -lu.solve(dh);
  }
}

/// J_b (6x6) and J_m (6xn) of the end effector, rows [v_e; w_e], in B (zero columns for the joints
/// after the end effector's body). Requires forwardKinematics.
template <typename S>
void computeEndEffectorJacobians(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data) {
  const Vec3<S> pe = data.end_effector.t;
  data.Jb.setIdentity();
  data.Jb.template block<3, 3>(0, 3) = -skew<S>(pe);
  const int moving = model.endEffectorBody();  // joints 1..b move body b
  data.Jm.rightCols(model.nq() - moving).setZero();
  for (int k = 0; k < moving; ++k) {
    data.Jm.template block<3, 1>(0, k) =
        data.axis.col(k).cross(Vec3<S>(pe - data.joint_origin.col(k)));
    data.Jm.template block<3, 1>(3, k) = data.axis.col(k);
  }
}

/// J_g = J_m - J_b H_b^{-1} H_bm (Eq. 10). Requires forwardKinematics; computes H_b, H_bm, J_b, J_m.
template <typename S>
void computeGeneralizedJacobian(const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data) {
  computeMomentumMatrices(model, data);
  computeEndEffectorJacobians(model, data);
  data.Jg = data.Jm - data.Jb * data.Hb.partialPivLu().solve(data.Hbm);
}

}  // namespace aerom
