// aerom/kinematics/spatial.hpp: small typed values for rotations and rigid placements.
//
// Conventions used everywhere in aerom:
//  - SI units inside (m, kg, s) and radians; degrees appear only at input/output (units.hpp).
//  - A Placement<S> {R, t} maps coordinates of a point in a child frame C to its parent frame P:
//      x_P = R * x_C + t.
//    Composition reads left to right down the chain: T_0i = T_0(i-1) * T_(i-1)i.
//  - A rotation is always a proper orthonormal matrix (or a unit quaternion at integrator level);
//    a 3-vector is never used to stand for a finite rotation, except as an explicit rotation vector
//    (axis * angle, the SO(3) logarithm) for reporting and error measures.
//  - Everything is templated on the scalar so that ceres::Jet passes through (no branches on the
//    value of a scalar in the evaluation path, except in logSO3 near the identity, which is
//    Jet-safe by construction).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "aerom/kinematics/units.hpp"

namespace aerom {

template <typename S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Mat3 = Eigen::Matrix<S, 3, 3>;
template <typename S>
using Mat6 = Eigen::Matrix<S, 6, 6>;
template <typename S>
using VecX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using MatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Mat3X = Eigen::Matrix<S, 3, Eigen::Dynamic>;
template <typename S>
using Mat6X = Eigen::Matrix<S, 6, Eigen::Dynamic>;

/// [a]x, the cross-product matrix: skew(a) * b == a.cross(b).
template <typename S>
Mat3<S> skew(const Vec3<S>& a) {
  Mat3<S> m;
  m << S(0), -a.z(), a.y(), a.z(), S(0), -a.x(), -a.y(), a.x(), S(0);
  return m;
}

/// m [a]x [a]x, the parallel-axis term of an inertia (m [a]x^2 = m (a a^T - |a|^2 E)), written out:
/// each off-diagonal entry of the product has one nonzero term, (m a_j) a_i, and each diagonal
/// entry two, so this is exactly what the dense product (m * skew(a)) * skew(a) computes, at 12
/// multiplications instead of 36.
template <typename S>
Mat3<S> scaledSkewSquared(const S& m, const Vec3<S>& a) {
  const Vec3<S> ma = m * a;
  Mat3<S> r;
  r << -(ma[2] * a[2]) - ma[1] * a[1], ma[1] * a[0], ma[2] * a[0],  //
      ma[0] * a[1], -(ma[2] * a[2]) - ma[0] * a[0], ma[2] * a[1],     //
      ma[0] * a[2], ma[1] * a[2], -(ma[1] * a[1]) - ma[0] * a[0];
  return r;
}

/// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues' formula).
template <typename S, typename A>
Mat3<S> rotationAboutAxis(const Eigen::Matrix<A, 3, 1>& axis, const S& angle) {
  using std::cos;
  using std::sin;
  // R = c E + s [k]x + (1 - c) k k^T for a unit axis k (no matrix product needed).
  const S c = cos(angle), s = sin(angle), v = S(1) - c;
  const S x = S(axis.x()), y = S(axis.y()), z = S(axis.z());
  Mat3<S> R;
  R << c + v * x * x, v * x * y - s * z, v * x * z + s * y,  //
      v * x * y + s * z, c + v * y * y, v * y * z - s * x,   //
      v * x * z - s * y, v * y * z + s * x, c + v * z * z;
  return R;
}

/// log: SO(3) -> so(3), the rotation vector of R (angle in [0, pi)). Jet-safe near the identity.
template <typename S>
Vec3<S> logSO3(const Mat3<S>& R) {
  using std::acos;
  using std::sin;
  const Vec3<S> w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(theta) axis
  S c = (R.trace() - S(1)) / S(2);
  if (c > S(1)) c = S(1);
  if (c < S(-1)) c = S(-1);
  if (c > S(1.0 - 1e-10)) {
    // theta ~ 0: theta / (2 sin theta) = 1/2 + theta^2/12 + ...,  theta^2 ~ 2 (1 - c)
    return (S(0.5) + (S(1) - c) / S(6)) * w;
  }
  const S theta = acos(c);
  return (theta / (S(2) * sin(theta))) * w;
}

/// Roll-pitch-yaw (rad) of R with the convention R = Rz(yaw) * Ry(pitch) * Rx(roll)
/// (extrinsic x-y-z, as in URDF). Pitch in [-pi/2, pi/2].
template <typename S>
Vec3<S> rpyFromRotation(const Mat3<S>& R) {
  using std::asin;
  using std::atan2;
  S sp = -R(2, 0);
  if (sp > S(1)) sp = S(1);
  if (sp < S(-1)) sp = S(-1);
  return Vec3<S>(atan2(R(2, 1), R(2, 2)), asin(sp), atan2(R(1, 0), R(0, 0)));
}

/// Inverse of rpyFromRotation: R = Rz(yaw) * Ry(pitch) * Rx(roll).
template <typename S>
Mat3<S> rotationFromRpy(const Vec3<S>& rpy) {
  const Vec3<S> ex(S(1), S(0), S(0)), ey(S(0), S(1), S(0)), ez(S(0), S(0), S(1));
  return rotationAboutAxis<S, S>(ez, rpy.z()) * rotationAboutAxis<S, S>(ey, rpy.y()) *
         rotationAboutAxis<S, S>(ex, rpy.x());
}

/// A rigid placement: x_parent = R x_child + t.
template <typename S>
struct Placement {
  Mat3<S> R = Mat3<S>::Identity();
  Vec3<S> t = Vec3<S>::Zero();

  static Placement Identity() { return Placement{}; }
  Placement operator*(const Placement& b) const { return Placement{R * b.R, R * b.t + t}; }
  Vec3<S> act(const Vec3<S>& x) const { return R * x + t; }
  Placement inverse() const { return Placement{R.transpose(), -(R.transpose() * t)}; }
  template <typename T>
  Placement<T> cast() const {
    return Placement<T>{R.template cast<T>(), t.template cast<T>()};
  }
};

}  // namespace aerom
