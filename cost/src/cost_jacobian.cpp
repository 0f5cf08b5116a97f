// evaluateCostJacobians: tangent propagation through Magnus6 (see cost.hpp). The base twist and its
// derivatives come in closed form from the kinematics, in double; Jets only for the Magnus6
// exponent.
#include <ceres/jet.h>

#include <stdexcept>

#include "cost_terms_impl.hpp"

namespace aerom {
namespace {

using OmegaJet = ceres::Jet<double, 9>;   // the three Gauss-point inputs of magnus6Omega

// Right Jacobian of SO(3) and its inverse (Exp(a + da) = Exp(a) Exp(J_r(a) da)).
Mat3<double> rightJacobian(const Vec3<double>& a) {
  const double th2 = a.squaredNorm(), th = std::sqrt(th2);
  const Mat3<double> K = skew<double>(a);
  double c1, c2;  // (1 - cos)/th^2, (th - sin)/th^3
  if (th < 1e-4) {
    c1 = 0.5 - th2 / 24.0;
    c2 = 1.0 / 6.0 - th2 / 120.0;
  } else {
    c1 = (1 - std::cos(th)) / th2;
    c2 = (th - std::sin(th)) / (th2 * th);
  }
  return Mat3<double>::Identity() - c1 * K + c2 * K * K;
}

Mat3<double> rightJacobianInverse(const Vec3<double>& a) {
  const double th2 = a.squaredNorm(), th = std::sqrt(th2);
  const Mat3<double> K = skew<double>(a);
  const double c = th < 1e-4 ? 1.0 / 12.0 + th2 / 720.0 : 1.0 / th2 - (1 + std::cos(th)) / (2 * th * std::sin(th));
  return Mat3<double>::Identity() + 0.5 * K + c * K * K;
}

// Gradient of the weighted norm (weightedNorm, M = diag(w)) with respect to x.
void normGradient(const double* x, const double* w, int n, NormKind kind, double eps, double* grad) {
  double sq = 0;
  for (int i = 0; i < n; ++i) sq += (w[i] * x[i]) * (w[i] * x[i]);
  for (int i = 0; i < n; ++i) {
    const double d = w[i] * w[i] * x[i];
    switch (kind) {
      case NormKind::Squared: grad[i] = 2 * d; break;
      case NormKind::Smooth: grad[i] = d / std::sqrt(sq + eps * eps); break;
      case NormKind::Paper:
      default: grad[i] = sq == 0 ? 0.0 : d / std::sqrt(sq); break;
    }
  }
}

// W times the n x nx matrix d q^(d)(t) / dx, for an r x n matrix W, without forming that matrix:
// it is block diagonal (joint i's row holds the basis weights w in joint i's columns), so column
// i * per + k of the product is W(:, i) w_k. This is what the tangent propagation multiplies by
// at every Gauss point; the dense product cost r n nx and two allocations there.
template <typename Derived>
Eigen::Matrix<double, Derived::RowsAtCompileTime, Eigen::Dynamic> timesBasis(const Eigen::MatrixBase<Derived>& W,
                                                                            const BezierFormulation& f, double T,
                                                                            int derivative, double t) {
  double w[kMaxBezierDegree + 1];
  f.basisWeights(T, derivative, t / T, w);
  const int n = f.joints(), per = f.pointsPerJoint();
  const Eigen::Map<const Eigen::RowVectorXd> weights(w, per);
  Eigen::Matrix<double, Derived::RowsAtCompileTime, Eigen::Dynamic> out(W.rows(), f.decisionSize());
  for (int i = 0; i < n; ++i) out.middleCols(i * per, per).noalias() = W.col(i) * weights;
  return out;
}

// The n x nx matrix d q^(d)(t) / dx.
Eigen::MatrixXd basisMatrix(const BezierFormulation& f, double T, int derivative, double t) {
  const DecisionBasis b = f.basis(T, derivative, t / T);
  const int n = f.joints(), per = static_cast<int>(b.w.size());
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, f.decisionSize());
  for (int i = 0; i < n; ++i) B.block(i, i * per, 1, per) = b.w.transpose();
  return B;
}

class Tangent {
 public:
  Tangent(const PlanningProblem& p, const BezierTrajectory<double>& traj)
      : p_(p), traj_(traj), n_(p.model().nq()), q_(n_), qd_(n_), data_(p.model()) {}

  // Base angular velocity at t and its derivative with respect to x (3 x nx): w = W(q) qdot with
  // [v_0; w_0] = -H_b^{-1} H_bm qdot (Eq. 10), so d w / d qdot = W(q), and d w / dq at fixed
  // qdot in closed form (computeBaseTwistDerivative), both in double.
  // Called on a free base only (the step is skipped for BaseMode::Fixed).
  Vec3<double> twist(double t, Eigen::Matrix<double, 3, Eigen::Dynamic>& G) {
    traj_.evaluate(t, &q_, &qd_);
    forwardKinematics(p_.model(), data_, q_);
    computeMomentumMatrices(p_.model(), data_);
    computeBaseTwistDerivative(p_.model(), data_, qd_, p_.mode);
    const Eigen::Matrix<double, 6, Eigen::Dynamic> map = -data_.Hb_lu.solve(data_.Hbm);
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Wqd = map.bottomRows<3>();
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Wq = data_.dtwist_dq.bottomRows<3>();
    G = timesBasis(Wq, p_.formulation, p_.T, 0, t) + timesBasis(Wqd, p_.formulation, p_.T, 1, t);
    return Wqd * qd_;
  }

  // rho_g(q(t)) and d rho_g / dx (3 x nx): d rho_g / dq = (1/M) sum_i m_i J_Ti, the top rows of
  // H_bm over M (kinematics.hpp), in double.
  Vec3<double> systemCom(double t, Eigen::Matrix<double, 3, Eigen::Dynamic>& D) {
    traj_.evaluate(t, &q_);
    forwardKinematics(p_.model(), data_, q_);
    computeMomentumMatrices(p_.model(), data_);
    D = timesBasis(data_.Hbm.topRows<3>() / data_.total_mass, p_.formulation, p_.T, 0, t);
    return data_.system_com;
  }

 private:
  const PlanningProblem& p_;
  const BezierTrajectory<double>& traj_;
  int n_;
  VecX<double> q_, qd_;
  KinematicsData data_;
};

// The base attitude along the Magnus6 steps and Theta = d theta / dx (3 x nx, right
// perturbations R Exp(dtheta)), propagated step by step (cost.hpp, evaluateCostJacobians):
//     R_{k+1} = R_k Exp(psi_k),   Theta_{k+1} = Exp(psi_k)^T Theta_k + J_r(psi_k) dpsi_k/dx.
class AttitudeTangent {
 public:
  AttitudeTangent(const PlanningProblem& p, Tangent& tangent)
      : attitude(p.base_initial.attitude), Theta(Eigen::MatrixXd::Zero(3, p.decisionSize())), tangent_(tangent) {}

  void step(double t, double h) {
    constexpr double c = detail::kMagnus6Node;
    const Vec3<double> A1 = -tangent_.twist(t + (0.5 - c) * h, G1_), A2 = -tangent_.twist(t + 0.5 * h, G2_),
                       A3 = -tangent_.twist(t + (0.5 + c) * h, G3_);
    Vec3<OmegaJet> a1, a2, a3;
    for (int r = 0; r < 3; ++r) {
      a1[r] = OmegaJet(A1[r], r);
      a2[r] = OmegaJet(A2[r], 3 + r);
      a3[r] = OmegaJet(A3[r], 6 + r);
    }
    const Vec3<OmegaJet> om = detail::magnus6Omega(a1, a2, a3, h);
    Eigen::Matrix<double, 3, 9> dOm;
    Vec3<double> omega;
    for (int r = 0; r < 3; ++r) {
      omega[r] = om[r].a;
      for (int k = 0; k < 9; ++k) dOm(r, k) = om[r].v[k];
    }
    // psi = -Omega(A), A_g = -w_g: dpsi/dx = sum_g dOmega/dA_g G_g.
    const Eigen::Matrix<double, 3, Eigen::Dynamic> Dpsi =
        dOm.leftCols<3>() * G1_ + dOm.middleCols<3>(3) * G2_ + dOm.rightCols<3>() * G3_;
    const Vec3<double> psi = -omega;
    const Eigen::Quaterniond E = detail::quaternionExp(psi);
    Theta = E.toRotationMatrix().transpose() * Theta + rightJacobian(psi) * Dpsi;
    attitude = attitude * E;
  }

  Eigen::Quaterniond attitude;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Theta;

 private:
  Tangent& tangent_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> G1_, G2_, G3_;
};

}  // namespace

std::vector<BasePoseJacobian> basePoseJacobians(const PlanningProblem& p, const double* x, const std::vector<double>& times) {
  if (!costJacobiansAvailable(p))
    throw std::invalid_argument("basePoseJacobians: needs the magnus6 integrator");
  const int nx = p.decisionSize();
  const BezierTrajectory<double> traj(p.formulation.controlPoints(x), p.T);
  Tangent tangent(p, traj);
  AttitudeTangent state(p, tangent);
  const bool moving = p.mode != BaseMode::Fixed;
  Vec3<double> rg = p.base_initial.position;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Drho;
  if (moving) rg += p.base_initial.attitude.normalized().toRotationMatrix() * tangent.systemCom(0.0, Drho);
  std::vector<BasePoseJacobian> out;
  out.reserve(times.size());
  detail::forEachStepThrough(
      times, p.T / p.integrator.steps,
      [&](double t, double h) {
        if (moving) state.step(t, h);
      },
      [&](size_t k) {
        BasePoseJacobian j;
        j.pose.attitude = state.attitude;
        const Mat3<double> R = state.attitude.normalized().toRotationMatrix();
        if (!moving) {
          j.pose.position = p.base_initial.position;
          j.attitude = j.position = Eigen::MatrixXd::Zero(3, nx);
        } else {
          const Vec3<double> rho = tangent.systemCom(times[k], Drho);
          j.pose.position = rg - R * rho;  // the CoM invariant (closedFormPosition)
          j.attitude = state.Theta;
          j.position = R * skew<double>(rho) * state.Theta - R * Drho;
        }
        out.push_back(std::move(j));
      });
  return out;
}

bool costJacobiansAvailable(const PlanningProblem& p) {
  return p.integrator.kind == IntegratorKind::Magnus6;
}

CostJacobians evaluateCostJacobians(const PlanningProblem& p, const double* x) {
  if (!costJacobiansAvailable(p))  // before the plain evaluation, which works on any fixed-step method
    throw std::invalid_argument("evaluateCostJacobians: needs the magnus6 integrator");
  return evaluateCostJacobians(p, x, evaluateCostTerms<double>(p, p.model(), x));
}

CostJacobians evaluateCostJacobians(const PlanningProblem& p, const double* x, CostTerms<double> terms_at_x) {
  if (!costJacobiansAvailable(p))
    throw std::invalid_argument("evaluateCostJacobians: needs the magnus6 integrator");
  if (terms_at_x.node_poses.size() != static_cast<size_t>(p.quadrature.panels * p.quadrature.points))
    throw std::invalid_argument("evaluateCostJacobians: terms_at_x must hold one pose per quadrature node");
  const int n = p.model().nq(), nx = p.decisionSize();
  CostJacobians out;
  out.terms = std::move(terms_at_x);
  const BezierTrajectory<double> traj(p.formulation.controlPoints(x), p.T);
  Tangent tangent(p, traj);
  std::vector<double> nodes, weights;
  gaussLegendreNodes(p.T, p.quadrature, nodes, weights);
  std::vector<double> times = nodes;
  times.push_back(p.T);

  out.objective = Eigen::RowVectorXd::Zero(nx);
  const Eigen::MatrixXd B_end = basisMatrix(p.formulation, p.T, 0, p.T);  // d q(T) / dx
  out.dq = p.formulation.freeEnd() ? Eigen::MatrixXd::Zero(n, nx) : B_end;
  out.base_error = Eigen::MatrixXd::Zero(6, nx);
  out.ee_error = Eigen::MatrixXd::Zero(6, nx);
  const Mat3<double> R0T = p.base_initial.attitude.normalized().toRotationMatrix().transpose();
  const Mat3<double> R_ref = p.base_reference.attitude.normalized().toRotationMatrix();
  const bool moving = p.mode != BaseMode::Fixed;

  // State: the pose (as magnus6Step computes it) and Theta = d theta / dx.
  AttitudeTangent state(p, tangent);
  const Eigen::Quaterniond& attitude = state.attitude;
  const Eigen::Matrix<double, 3, Eigen::Dynamic>& Theta = state.Theta;
  Eigen::Matrix<double, 3, Eigen::Dynamic> Drho;
  double grad6[6];
  const auto step = [&](double t, double h) {
    if (moving) state.step(t, h);
  };
  // Pose error [p - p_a; log(R_a^T R)] derivative at time t for the current state.
  const auto poseErrorJacobian = [&](double t, const Vec3<double>& rot_error, const Mat3<double>& R) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(6, nx);
    if (!moving) return D;
    const Vec3<double> rho = tangent.systemCom(t, Drho);
    D.topRows(3) = R * skew<double>(rho) * Theta - R * Drho;
    D.bottomRows(3) = rightJacobianInverse(rot_error) * Theta;
    return D;
  };
  // d dchi_e / dx at T (see cost.hpp): the base pose part, then the arm's J_m through d q(T)/dx.
  const auto endEffectorErrorJacobian = [&](const Mat3<double>& R) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(6, nx);
    KinematicsData data(p.model());
    Eigen::VectorXd qT(n);
    traj.evaluate(p.T, &qT);
    forwardKinematics(p.model(), data, qT);
    computeEndEffectorJacobians(p.model(), data);
    const Eigen::MatrixXd Jv = data.Jm.topRows(3) * B_end, Jw = data.Jm.bottomRows(3) * B_end;
    Eigen::Matrix<double, 3, Eigen::Dynamic> rotation = Jw;  // in B
    D.topRows(3) = R * Jv;
    if (moving) {
      const Vec3<double> rho = tangent.systemCom(p.T, Drho);
      D.topRows(3) += R * skew<double>(rho) * Theta - R * Drho - R * skew<double>(data.end_effector.t) * Theta;
      rotation += Theta;
    }
    D.bottomRows(3) = rightJacobianInverse(out.terms.ee_error.tail<3>()) * data.end_effector.R.transpose() * rotation;
    return D;
  };
  const Eigen::VectorXd& qref = p.q_reference ? *p.q_reference : p.formulation.q0();
  Eigen::VectorXd q(n), gq(n);
  const auto node = [&](size_t k) {
    const double t = times[k];
    const Mat3<double> R = attitude.normalized().toRotationMatrix();
    if (k < nodes.size()) {
      const BasePose<double>& pose = out.terms.node_poses[k];
      const Vec3<double> phi = logSO3<double>(Mat3<double>(R0T * R));
      out.node_rotation.push_back(phi);
      out.node_rotation_jacobian.push_back(moving ? Eigen::MatrixXd(rightJacobianInverse(phi) * Theta)
                                                  : Eigen::MatrixXd::Zero(3, nx));
      if (p.gamma1_weight > 0) {
        const Eigen::Matrix<double, 6, 1> e = detail::poseError(pose, p.base_reference.position, R_ref);
        normGradient(e.data(), p.M1.data(), 6, p.norm, p.smooth_eps, grad6);
        const Eigen::MatrixXd D = poseErrorJacobian(t, e.tail<3>(), R);
        out.objective += p.gamma1_weight * weights[k] * Eigen::Map<const Eigen::RowVectorXd>(grad6, 6) * D;
      }
      if (p.gamma2_weight > 0) {
        traj.evaluate(t, &q);
        const Eigen::VectorXd d = q - qref;
        normGradient(d.data(), p.M2.data(), n, p.norm, p.smooth_eps, gq.data());
        out.objective += p.gamma2_weight * weights[k] * timesBasis(gq.transpose(), p.formulation, p.T, 0, t);
      }
    } else {
      if (p.base_desired) out.base_error = poseErrorJacobian(t, out.terms.base_error.tail<3>(), R);
      if (p.ee_desired) out.ee_error = endEffectorErrorJacobian(R);
    }
  };
  detail::forEachStepThrough(times, p.T / p.integrator.steps, step, node);
  return out;
}

}  // namespace aerom
