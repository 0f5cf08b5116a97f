#include "aerom/cost/dynamics.hpp"

#include <ceres/jet.h>

#include <stdexcept>

namespace aerom {

JointTorques jointTorques(const RobotModel& model, const VecX<double>& q, const VecX<double>& qdot,
                          const VecX<double>& qddot, BaseMode mode) {
  using J = ceres::Jet<double, 1>;  // value and d/dt
  const int n = model.nq();
  if (q.size() != n || qdot.size() != n || qddot.size() != n)
    throw std::invalid_argument("jointTorques: q, qdot and qddot must have the model's nq entries");
  const RobotModelTpl<J> m = model.cast<J>();
  VecX<J> qj(n), qdj(n);
  for (int i = 0; i < n; ++i) {
    qj[i] = J(q[i], 0);
    qj[i].v[0] = qdot[i];
    qdj[i] = J(qdot[i], 0);
    qdj[i].v[0] = qddot[i];
  }
  KinematicsDataTpl<J> d(m);
  const BaseTwist<J> twist = baseTwist(m, d, qj, qdj, mode);  // runs forwardKinematics
  const auto value = [](const Vec3<J>& u) { return Vec3<double>(u[0].a, u[1].a, u[2].a); };
  const auto rateInB = [](const Vec3<J>& u) { return Vec3<double>(u[0].v[0], u[1].v[0], u[2].v[0]); };
  const Vec3<J> v0 = twist.linear, w0 = twist.angular;
  const Vec3<double> w0v = value(w0);

  // Per body: absolute CoM velocity V and angular velocity Omega (in B), their inertial rates.
  std::vector<Vec3<double>> accel(n + 1), momentum_rate(n + 1), rho(n + 1);
  J K = J(0.0);
  Vec3<double> P_rate = Vec3<double>::Zero();
  Eigen::Matrix<J, 3, Eigen::Dynamic> JT(3, n), JR(3, n);
  for (int i = 0; i <= n; ++i) {
    Vec3<J> V = v0, Omega = w0;
    if (i > 0) {
      bodyJacobians(d, i, JT, JR);
      const Vec3<J> r = d.com.col(i);
      V += w0.cross(r) + JT * qdj;
      Omega += JR * qdj;
    }
    const J mass = i == 0 ? m.base.mass : m.links[i - 1].mass;
    const Vec3<J> L = d.inertia[i] * Omega;
    K += 0.5 * (mass * V.squaredNorm() + Omega.dot(L));
    accel[i] = rateInB(V) + w0v.cross(value(V));
    momentum_rate[i] = rateInB(L) + w0v.cross(value(L));
    rho[i] = value(Vec3<J>(d.com.col(i)));
    P_rate += mass.a * accel[i];
  }
  JointTorques out;
  out.tau.resize(n);
  for (int j = 0; j < n; ++j) {
    const Vec3<double> p = value(Vec3<J>(d.joint_origin.col(j))), k = value(Vec3<J>(d.axis.col(j)));
    Vec3<double> moment = Vec3<double>::Zero();
    for (int i = j + 1; i <= n; ++i) moment += (rho[i] - p).cross(m.links[i - 1].mass.a * accel[i]) + momentum_rate[i];
    out.tau[j] = k.dot(moment);
  }
  out.power = out.tau.dot(qdot);
  out.kinetic_energy = K.a;
  out.kinetic_energy_rate = K.v[0];
  out.momentum_rate = P_rate;
  return out;
}

}  // namespace aerom
