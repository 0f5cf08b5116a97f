#pragma once
// The refine's motor torque limits |tau_i(t)| <= torque_max_i (JointLimits::torque_max) at the
// torque's extrema, as constraints that follow the iterate: TorqueWindows. Private to
// aerom::refine (refine.cpp); tests/test_refine.cpp checks its rows against dense samples and its
// gradients against central differences.
//
// As LimitWindows does for q, qdot and qddot: t in [0, T] is cut into equal windows, and per joint
// with a finite limit and per window there are two rows, g = max_window s tau_i(t; x) - s bound,
// s = +1, -1, bound = torque_max (1 - tightening). tau_i is not a polynomial in t, so the window's
// extremum comes from torqueRanges (samples, then Brent on the best sample's bracket:
// cost/dynamics.hpp). At the maximizer t* the gradient is s dtau_i(t*)/dx (Danskin), with
// dtau_i/dx = tau_q W0(u*) + tau_qdot W1(u*) + tau_qddot W2(u*), the torque's exact partials
// (jointTorqueJacobians) times the decision basis of q, qdot and qddot at u* = t*/T.
// A side whose extremum is below kPolishFraction of the bound is far from binding: it is not
// polished and its gradient is left zero (such a row is inactive in SLSQP's QP), which keeps the
// cost of an evaluation to the windows that matter.
// The PlanningProblem is borrowed: it must outlive the TorqueWindows.
#include "window_rows.hpp"

namespace aerom::detail {

class TorqueWindows final : public WindowRows {
 public:
  static constexpr int kSamplesPerWindow = 8;
  static constexpr double kPolishFraction = 0.5;

  TorqueWindows(const PlanningProblem& p, int windows, double tightening)
      : WindowRows(p, windows, tightening), gravity_(p.gravityInBase()) {
    if (p.limits.hasTorqueLimits())
      for (int i = 0; i < p.model().nq(); ++i)
        if (std::isfinite(p.limits.torque_max[i])) joints_.push_back(i);
    polish_above_.assign(p.model().nq(), HUGE_VAL);
    for (int i : joints_) polish_above_[i] = kPolishFraction * bound(i);
  }

  // Rows: per limited joint (ascending), per window, the upper side, then the lower one.
  int size() const override { return 2 * windows_ * static_cast<int>(joints_.size()); }
  std::vector<double> tolerances() const override {
    std::vector<double> tol;
    for (int i : joints_) tol.insert(tol.end(), 2 * windows_, 0.5 * tightening_ * p_.limits.torque_max[i]);
    return tol;
  }
  std::vector<double> relaxations() const override {
    std::vector<double> r;
    for (int i : joints_) r.insert(r.end(), 2 * windows_, p_.limits.torque_max[i]);
    return r;
  }
  std::vector<double> certifiedRelaxations(const LimitCertificate& e) const override {
    std::vector<double> r;
    for (int i : joints_)
      r.insert(r.end(), 2 * windows_, e.torque_excess[i] > 0 ? p_.limits.torque_max[i] * e.torque_excess[i] : 0.0);
    return r;
  }


 private:
  double bound(int joint) const { return p_.limits.torque_max[joint] * (1 - tightening_); }

  void compute(const double* x, double* g, double* J) const override {
    const int nx = p_.decisionSize(), per = p_.formulation.pointsPerJoint(), n = p_.model().nq();
    const BezierTrajectory<double> traj(p_.formulation.controlPoints(x), p_.T);
    VecX<double> q(n), qd(n), qdd(n);
    const int limited = static_cast<int>(joints_.size());
    // Every joint's torque Jacobians at one time serve every row whose extremum is there (a window's
    // end is often the extremum of several joints, and of the windows on both sides of it).
    std::vector<std::pair<double, JointTorqueJacobians>> at_time;
    at_time.reserve(static_cast<size_t>(2 * limited * windows_));  // at most one per row: references stay valid
    const auto jacobiansAt = [&](double t) -> const JointTorqueJacobians& {
      for (const auto& [time, jt] : at_time)
        if (time == t) return jt;
      traj.evaluate(t, &q, &qd, &qdd);
      at_time.emplace_back(t, jointTorqueJacobians(p_.model(), q, qd, qdd, p_.mode, gravity_));
      return at_time.back().second;
    };
    for (int w = 0; w < windows_; ++w) {
      const double t0 = p_.T * w / windows_, t1 = w + 1 == windows_ ? p_.T : p_.T * (w + 1) / windows_;
      const std::vector<TorqueRange> r =
          torqueRanges(p_.model(), traj, p_.mode, t0, t1, kSamplesPerWindow, polish_above_, gravity_);
      for (int li = 0; li < limited; ++li) {
        const int i = joints_[li];
        for (const double s : {1.0, -1.0}) {
          const int row = (li * windows_ + w) * 2 + (s > 0 ? 0 : 1);
          const double value = s > 0 ? r[i].hi : r[i].lo, t = s > 0 ? r[i].t_hi : r[i].t_lo;
          g[row] = s * value - bound(i);
          if (std::abs(value) < polish_above_[i]) continue;  // far from binding: no gradient
          const JointTorqueJacobians& jt = jacobiansAt(t);
          const double u = std::clamp(t / p_.T, 0.0, 1.0);
          const DecisionBasis b0 = p_.formulation.basis(p_.T, 0, u), b1 = p_.formulation.basis(p_.T, 1, u),
                              b2 = p_.formulation.basis(p_.T, 2, u);
          for (int j = 0; j < n; ++j)
            for (int k = 0; k < per; ++k)
              J[static_cast<size_t>(row) * nx + j * per + k] =
                  s * (jt.tau_q(i, j) * b0.w[k] + jt.tau_qdot(i, j) * b1.w[k] + jt.tau_qddot(i, j) * b2.w[k]);
        }
      }
    }
  }

  std::vector<int> joints_;
  std::vector<double> polish_above_;
  Vec3<double> gravity_;  // m/s^2 in B (PlanningProblem::gravityInBase)
};

}  // namespace aerom::detail
