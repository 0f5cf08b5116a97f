// Definition of evaluateCostTerms<S> (fixed-step path). Included by exactly two translation units,
// one per scalar (cost_double.cpp, cost_jet.cpp), so the Jet instantiation is compiled once.
#pragma once

#include "aerom/cost.hpp"

namespace aerom {
namespace detail {

template <typename S>
Eigen::Matrix<S, 6, 1> poseError(const BasePose<S>& x, const Vec3<double>& p_ref, const Mat3<double>& R_ref) {
  Eigen::Matrix<S, 6, 1> e;
  e.template head<3>() = x.position - p_ref.template cast<S>();
  const Mat3<S> R = x.attitude.normalized().toRotationMatrix();
  e.template tail<3>() = logSO3<S>(Mat3<S>(R_ref.transpose().template cast<S>() * R));
  return e;
}

template <typename S>
S hullViolation(const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& C, double scale, const Eigen::VectorXd* lo,
                const Eigen::VectorXd& hi, bool symmetric) {
  S v = S(0);
  for (int i = 0; i < C.rows(); ++i) {
    for (int j = 0; j < C.cols(); ++j) {
      const S c = C(i, j) * scale;
      const S low = symmetric ? S(-hi[i]) : S((*lo)[i]);
      S term = S(0);
      if (c > S(hi[i])) term = c - S(hi[i]);
      if (c < low) term = low - c;
      v += term;
    }
  }
  return v;
}

/// The terms at t = T and the limit terms: dq, dchi_b, dchi_e, hull violations (both paths).
template <typename S>
void endTerms(const PlanningProblem& pr, const RobotModelTpl<S>& model, KinematicsDataTpl<S>& data,
              const BezierTrajectory<S>& traj, const BasePose<S>& final_pose, CostTerms<S>& out) {
  VecX<S> q(model.nq());
  traj.evaluate(pr.T, &q);
  // With a free end there is no q^f: q(T) is a decision, qf() only its guess.
  out.dq = pr.formulation.freeEnd() ? VecX<S>(VecX<S>::Zero(model.nq())) : VecX<S>(q - pr.formulation.qf().template cast<S>());
  out.final_pose = final_pose;
  out.base_error.setZero();
  if (pr.base_desired)
    out.base_error = poseError(final_pose, pr.base_desired->position,
                               pr.base_desired->attitude.normalized().toRotationMatrix());
  out.ee_error.setZero();
  if (pr.ee_desired) {
    bodyPlacements(model, data, q);  // the end effector's placement; no inertias needed
    const Mat3<S> Rb = final_pose.attitude.normalized().toRotationMatrix();
    const Vec3<S> pe = final_pose.position + Rb * data.end_effector.t;
    const Mat3<S> Re = Rb * data.end_effector.R;
    out.ee_error.template head<3>() = pe - pr.ee_desired->t.template cast<S>();
    out.ee_error.template tail<3>() = logSO3<S>(Mat3<S>(pr.ee_desired->R.transpose().template cast<S>() * Re));
  }
  const auto& L = pr.limits;
  out.limit_violation[0] = hullViolation<S>(traj.controlPoints(), 1.0, &L.q_min, L.q_max, false);
  out.limit_violation[1] = hullViolation<S>(traj.firstDifferences(), 1.0 / pr.T, nullptr, L.qdot_max, true);
  out.limit_violation[2] = traj.degree() >= 2 ? hullViolation<S>(traj.secondDifferences(), 1.0 / (pr.T * pr.T), nullptr,
                                                                 L.qddot_max, true)
                                              : S(0);
}

}  // namespace detail

template <typename S>
CostTerms<S> evaluateCostTerms(const PlanningProblem& pr, const RobotModelTpl<S>& model, const S* x) {
  const int n = model.nq();
  if (!isFixedStep(pr.integrator.kind))
    throw std::invalid_argument("evaluateCostTerms<S>: needs a fixed-step integrator (rk4, lie, magnus4, magnus6)");
  const BezierTrajectory<S> traj(pr.formulation.controlPoints(x), pr.T);
  std::vector<double> nodes, weights;
  gaussLegendreNodes(pr.T, pr.quadrature, nodes, weights);
  std::vector<double> times = nodes;
  times.push_back(pr.T);

  BasePose<S> init;
  init.attitude = pr.base_initial.attitude.template cast<S>();
  init.position = pr.base_initial.position.template cast<S>();
  BaseTwistSignal<S> signal(model, traj, pr.mode);
  const std::vector<BasePose<S>> poses =
      integrateFixedStepThrough(signal, init, pr.integrator.kind, times, pr.T / pr.integrator.steps);

  CostTerms<S> out;
  out.node_poses.assign(poses.begin(), poses.end() - 1);
  const Mat3<double> R_ref = pr.base_reference.attitude.normalized().toRotationMatrix();
  VecX<S> q(n);
  if (pr.gamma1_weight > 0) {
    for (size_t k = 0; k < nodes.size(); ++k) {
      const Eigen::Matrix<S, 6, 1> e = detail::poseError(poses[k], pr.base_reference.position, R_ref);
      out.node_terms.push_back(pr.gamma1_weight * weights[k] *
                               weightedNorm(e.data(), pr.M1.data(), 6, pr.norm, pr.smooth_eps));
      const double s = std::sqrt(pr.gamma1_weight * weights[k]);
      for (int j = 0; j < 6; ++j) out.node_residuals.push_back(s * pr.M1[j] * e[j]);
      out.gamma1 += out.node_terms.back();
    }
  }
  if (pr.gamma2_weight > 0) {
    const Eigen::VectorXd& qref = pr.q_reference ? *pr.q_reference : pr.formulation.q0();
    for (size_t k = 0; k < nodes.size(); ++k) {
      traj.evaluate(nodes[k], &q);
      const VecX<S> d = q - qref.template cast<S>();
      out.node_terms.push_back(pr.gamma2_weight * weights[k] *
                               weightedNorm(d.data(), pr.M2.data(), n, pr.norm, pr.smooth_eps));
      const double s = std::sqrt(pr.gamma2_weight * weights[k]);
      for (int j = 0; j < n; ++j) out.node_residuals.push_back(s * pr.M2[j] * d[j]);
      out.gamma2 += out.node_terms.back();
    }
  }

  detail::endTerms(pr, model, signal.data(), traj, poses.back(), out);
  return out;
}

}  // namespace aerom
