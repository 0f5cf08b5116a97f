#include "aerom/cost/dynamics.hpp"

#include "aerom/cost.hpp"
#include "aerom/cost/sampled_minimum.hpp"

#include <ceres/jet.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace aerom {
namespace {

template <typename S>
struct TorqueTerms {
  VecX<S> tau;
  Vec3<S> momentum_rate = Vec3<S>::Zero();  // d/dt of the total linear momentum, in B
};

// The Newton-Euler subtree sums of the header with the closed-form rates, on any scalar S (double,
// or Jets over the motion). Two passes: the bodies' accelerations with the base's held at zero
// (the bias), then the base acceleration that keeps the momentum's rate zero, added back.
template <typename S>
TorqueTerms<S> torqueTerms(const RobotModelTpl<S>& m, KinematicsDataTpl<S>& d, const VecX<S>& q, const VecX<S>& qdot,
                           const VecX<S>& qddot, BaseMode mode, const Vec3<double>& gravity) {
  const int n = m.nq();
  const BaseTwist<S> twist = baseTwist(m, d, q, qdot, mode);  // runs forwardKinematics
  const Vec3<S> v0 = twist.linear, w0 = twist.angular;
  // Per body b (0 = base): mass times the inertial CoM acceleration, and the inertial rate of its
  // angular momentum about its CoM, both in B, first with dv0 = dw0 = 0.
  std::vector<Vec3<S>> mass_accel(n + 1), momentum_rate(n + 1);
  mass_accel[0] = m.base.mass * w0.cross(v0);
  momentum_rate[0] = w0.cross(Vec3<S>(d.inertia[0] * w0));
  // The motion of the current body relative to B: v(x) = wr x x + s, and its rate.
  Vec3<S> wr = Vec3<S>::Zero(), dwr = Vec3<S>::Zero(), s = Vec3<S>::Zero(), ds = Vec3<S>::Zero();
  for (int j = 0; j < n; ++j) {
    const Vec3<S> k = d.axis.col(j), p = d.joint_origin.col(j);
    const Vec3<S> dk = wr.cross(k);           // k_j is fixed in its parent body j
    const Vec3<S> dp = wr.cross(p) + s;       // so is p_j
    dwr += dk * qdot[j] + k * qddot[j];
    wr += k * qdot[j];
    ds += p.cross(k) * qddot[j] + (dp.cross(k) + p.cross(dk)) * qdot[j];
    s += p.cross(k) * qdot[j];
    const int b = j + 1;
    const Vec3<S> rho = d.com.col(b);
    const Vec3<S> vr = wr.cross(rho) + s, dvr = dwr.cross(rho) + wr.cross(vr) + ds;
    const Vec3<S> V = v0 + w0.cross(rho) + vr;
    const Vec3<S> dV = w0.cross(vr) + dvr;
    mass_accel[b] = m.links[j].mass * (dV + w0.cross(V));
    const Mat3<S>& I = d.inertia[b];
    const Vec3<S> Omega = w0 + wr;
    const Vec3<S> L = I * Omega;
    const Vec3<S> dL = wr.cross(L) - I * wr.cross(Omega) + I * dwr;  // (dI) Omega + I dOmega
    momentum_rate[b] = dL + w0.cross(L);
  }
  if (mode == BaseMode::Free) {
    // Zero momentum at all times, so zero rate: H_b [dv0; dw0] = -[F; N], F and N the bias's
    // force and moment about the B origin, H_b the system inertia in B (kinematics.hpp), solved by
    // the block elimination baseTwist uses (3x3: the system inertia about its CoM).
    Vec3<S> F = Vec3<S>::Zero(), N = Vec3<S>::Zero(), c = Vec3<S>::Zero();
    Mat3<S> Hw = Mat3<S>::Zero();
    S M = S(0);
    for (int b = 0; b <= n; ++b) {
      const S mass = b == 0 ? m.base.mass : m.links[b - 1].mass;
      const Vec3<S> rho = d.com.col(b);
      F += mass_accel[b];
      N += rho.cross(mass_accel[b]) + momentum_rate[b];
      M += mass;
      c += mass * rho;
      Hw += d.inertia[b] - scaledSkewSquared<S>(mass, rho);
    }
    const Mat3<S> cx = skew<S>(c);
    const Mat3<S> I_sys = Hw + cx * cx / M;
    const Vec3<S> dw0 = I_sys.inverse() * Vec3<S>(c.cross(F) / M - N);
    const Vec3<S> dv0 = (c.cross(dw0) - F) / M;
    for (int b = 0; b <= n; ++b) {
      const S mass = b == 0 ? m.base.mass : m.links[b - 1].mass;
      mass_accel[b] += mass * (dv0 + dw0.cross(Vec3<S>(d.com.col(b))));
      momentum_rate[b] += d.inertia[b] * dw0;
    }
  }
  TorqueTerms<S> out;
  out.tau.resize(n);
  for (int b = 0; b <= n; ++b) out.momentum_rate += mass_accel[b];
  // Backward sweep: force and moment about the B origin of the bodies beyond joint j, each body's
  // m a less its weight m g (zero g for a free base: checkGravity).
  const Vec3<S> g = gravity.template cast<S>();
  Vec3<S> force = Vec3<S>::Zero(), moment = Vec3<S>::Zero();
  for (int j = n - 1; j >= 0; --j) {
    const int b = j + 1;
    const Vec3<S> net = mass_accel[b] - m.links[j].mass * g;
    force += net;
    moment += Vec3<S>(d.com.col(b)).cross(net) + momentum_rate[b];
    const Vec3<S> p = d.joint_origin.col(j), k = d.axis.col(j);
    out.tau[j] = k.dot(Vec3<S>(moment - p.cross(force)));
  }
  return out;
}

struct EnergyRates {
  double kinetic = 0, kinetic_rate = 0, potential_rate = 0;
};

// K(q, qdot) and V(q) = -sum m_i g . rho_i with a dual number in time (q -> q + eps qdot,
// qdot -> qdot + eps qddot): the energies' exact rates, independent of the closed-form rates in
// torqueTerms. (V's rate needs no rotation of B: with gravity the base is fixed.)
EnergyRates energyRates(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                        const VecX<double>& qddot, BaseMode mode, const Vec3<double>& gravity) {
  using J = ceres::Jet<double, 1>;
  const int n = model.nq();
  const RobotModelTpl<J> m = model.cast<J>();
  VecX<J> qj(n), qdj(n);
  for (int i = 0; i < n; ++i) {
    qj[i] = J(q[i], 0);
    qj[i].v[0] = qdot[i];
    qdj[i] = J(qdot[i], 0);
    qdj[i].v[0] = qddot[i];
  }
  KinematicsDataTpl<J> d(m);
  const BaseTwist<J> twist = baseTwist(m, d, qj, qdj, mode);
  J K = J(0.0), potential = J(0.0);
  const Vec3<J> g = gravity.cast<J>();
  Eigen::Matrix<J, 3, Eigen::Dynamic> JT(3, n), JR(3, n);
  for (int i = 0; i <= n; ++i) {
    Vec3<J> V = twist.linear, Omega = twist.angular;
    if (i > 0) {
      bodyJacobians(d, i, JT, JR);
      V += twist.angular.cross(Vec3<J>(d.com.col(i))) + JT * qdj;
      Omega += JR * qdj;
    }
    const J mass = i == 0 ? m.base.mass : m.links[i - 1].mass;
    K += 0.5 * (mass * V.squaredNorm() + Omega.dot(d.inertia[i] * Omega));
    if (i > 0) potential -= mass * g.dot(Vec3<J>(d.com.col(i)));
  }
  return {K.a, K.v[0], potential.v[0]};
}

void checkSizes(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot, const VecX<double>& qddot,
                const char* who) {
  const int n = model.nq();
  if (q.size() != n || qdot.size() != n || qddot.size() != n)
    throw std::invalid_argument(std::string(who) + ": q, qdot and qddot must have the model's nq entries");
}

}  // namespace

void checkGravity(BaseMode mode, const Vec3<double>& gravity, const char* who) {
  if (!gravity.allFinite()) throw std::invalid_argument(std::string(who) + ": gravity must be finite");
  if (mode == BaseMode::Free && !gravity.isZero(0))
    throw std::invalid_argument(std::string(who) + ": gravity needs a fixed base (" + kFreeBaseGravityReason + ")");
}

JointTorques jointTorques(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                          const VecX<double>& qddot, BaseMode mode, const Vec3<double>& gravity) {
  checkSizes(model, q, qdot, qddot, "jointTorques");
  checkGravity(mode, gravity, "jointTorques");
  KinematicsData d(model);
  const TorqueTerms<double> t = torqueTerms(model, d, q, qdot, qddot, mode, gravity);
  JointTorques out;
  out.tau = t.tau;
  out.power = out.tau.dot(qdot);
  const EnergyRates e = energyRates(model, q, qdot, qddot, mode, gravity);
  out.kinetic_energy = e.kinetic;
  out.kinetic_energy_rate = e.kinetic_rate;
  out.potential_energy_rate = e.potential_rate;
  out.momentum_rate = t.momentum_rate;
  return out;
}

JointTorqueJacobians jointTorqueJacobians(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                                          const VecX<double>& qddot, BaseMode mode, const Vec3<double>& gravity) {
  checkSizes(model, q, qdot, qddot, "jointTorqueJacobians");
  checkGravity(mode, gravity, "jointTorqueJacobians");
  using D = ceres::Jet<double, 3>;  // d/dq_j, d/dqdot_j, d/dqddot_j of one joint j at a time
  const int n = model.nq();
  const RobotModelTpl<D> md = model.cast<D>();
  KinematicsDataTpl<D> data(md);
  JointTorqueJacobians out;
  out.tau = VecX<double>::Zero(n);
  out.tau_q.resize(n, n);
  out.tau_qdot.resize(n, n);
  out.tau_qddot.resize(n, n);
  VecX<D> qd(n), qdd(n), qddd(n);
  for (int i = 0; i < n; ++i) {
    qd[i] = D(q[i]);
    qdd[i] = D(qdot[i]);
    qddd[i] = D(qddot[i]);
  }
  for (int j = 0; j < n; ++j) {
    qd[j].v[0] = qdd[j].v[1] = qddd[j].v[2] = 1.0;
    const TorqueTerms<D> t = torqueTerms(md, data, qd, qdd, qddd, mode, gravity);
    qd[j].v[0] = qdd[j].v[1] = qddd[j].v[2] = 0.0;
    for (int i = 0; i < n; ++i) {
      out.tau[i] = t.tau[i].a;
      out.tau_q(i, j) = t.tau[i].v[0];
      out.tau_qdot(i, j) = t.tau[i].v[1];
      out.tau_qddot(i, j) = t.tau[i].v[2];
    }
  }
  return out;
}

std::vector<TorqueRange> torqueRanges(const RobotModel& model, const BezierTrajectory<double>& traj, BaseMode mode,
                                      double t0, double t1, int samples, const std::vector<double>& polish_above,
                                      const Vec3<double>& gravity) {
  const int n = model.nq();
  checkGravity(mode, gravity, "torqueRanges");
  if (!(t0 >= 0 && t0 < t1 && t1 <= traj.duration() * (1 + 1e-15)) || samples < 2)
    throw std::invalid_argument("torqueRanges: needs 0 <= t0 < t1 <= T and samples >= 2");
  if (!polish_above.empty() && static_cast<int>(polish_above.size()) != n)
    throw std::invalid_argument("torqueRanges: polish_above must be empty or have nq entries");
  KinematicsData d(model);
  VecX<double> q(n), qd(n), qdd(n);
  const auto torquesAt = [&](double t) {
    traj.evaluate(t, &q, &qd, &qdd);
    return torqueTerms(model, d, q, qd, qdd, mode, gravity).tau;
  };
  std::vector<TorqueRange> out(n);
  const double h = (t1 - t0) / samples;
  const auto timeOf = [&](int k) { return k == samples ? t1 : t0 + k * h; };
  Eigen::MatrixXd tau(n, samples + 1);  // column k: the sample at timeOf(k)
  for (int k = 0; k <= samples; ++k) {
    tau.col(k) = torquesAt(timeOf(k));
    for (int i = 0; i < n; ++i) {
      if (k == 0 || tau(i, k) < out[i].lo) out[i].lo = tau(i, k), out[i].t_lo = timeOf(k);
      if (k == 0 || tau(i, k) > out[i].hi) out[i].hi = tau(i, k), out[i].t_hi = timeOf(k);
    }
  }
  std::vector<double> times(samples + 1), values(samples + 1);
  for (int k = 0; k <= samples; ++k) times[k] = timeOf(k);
  for (int i = 0; i < n; ++i) {
    for (const double side : {1.0, -1.0}) {
      double& best = side > 0 ? out[i].hi : out[i].lo;
      double& when = side > 0 ? out[i].t_hi : out[i].t_lo;
      if (!polish_above.empty() && std::abs(best) < polish_above[i]) continue;
      // The side's extrema are the minima of -side tau_i (sampled_minimum.hpp).
      for (int k = 0; k <= samples; ++k) values[k] = -side * tau(i, k);
      polishSampledMinima(
          times.data(), values.data(), 0, samples, 100, [&](double t) { return -side * torquesAt(t)[i]; },
          [&](int k) { return polish_above.empty() || std::abs(tau(i, k)) >= polish_above[i]; },
          [&](double t, double value) {
            if (-value > side * best) {
              best = -side * value;
              when = t;
            }
          });
    }
  }
  return out;
}

std::vector<TorquePeak> torquePeaks(const RobotModel& model, const BezierTrajectory<double>& traj, BaseMode mode,
                                    const Vec3<double>& gravity) {
  const std::vector<TorqueRange> r =
      torqueRanges(model, traj, mode, 0.0, traj.duration(), kTorquePeakSamples, {}, gravity);
  std::vector<TorquePeak> out(r.size());
  for (size_t i = 0; i < r.size(); ++i)
    out[i] = std::abs(r[i].hi) >= std::abs(r[i].lo) ? TorquePeak{std::abs(r[i].hi), r[i].t_hi}
                                                    : TorquePeak{std::abs(r[i].lo), r[i].t_lo};
  return out;
}

double torqueLimitExcess(const RobotModel& model, const BezierTrajectory<double>& traj, BaseMode mode,
                         const JointLimits& limits, const Vec3<double>& gravity) {
  if (!limits.hasTorqueLimits()) return 0.0;
  return torqueLimitExcess(torquePeaks(model, traj, mode, gravity), limits);
}

double torqueLimitExcess(const std::vector<TorquePeak>& peaks, const JointLimits& limits) {
  if (!limits.hasTorqueLimits()) return 0.0;
  if (limits.torque_max.size() != static_cast<Eigen::Index>(peaks.size()))
    throw std::invalid_argument("torqueLimitExcess: limits.torque_max must have one entry per joint");
  double excess = 0;
  for (size_t i = 0; i < peaks.size(); ++i) excess += std::max(0.0, peaks[i].peak_abs - limits.torque_max[i]);
  return excess;
}

}  // namespace aerom
