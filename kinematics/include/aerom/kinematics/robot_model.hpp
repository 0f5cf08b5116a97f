// aerom/kinematics/robot_model.hpp: the robot, as a constant model.
//
// An AEROM is a free-flying base (body 0, the UAV) carrying a serial chain of n revolute joints
// (bodies 1..n, the links). The model holds only constants; everything that changes with the
// configuration lives in KinematicsData (kinematics.hpp), one per thread.
//
// Frames (stated once, used everywhere):
//  - Base frame B: origin at the base centre of mass (the paper's r_0), axes those of the base
//    link of the robot file. The free-floating relations are written in B, so they depend on q
//    only, never on the base pose.
//  - Link frame i (i = 1..n): attached to link i at joint i; joint i rotates link i about
//    `axis` (unit vector, expressed in link frame i, which equals the joint frame) by q_i (rad):
//      T_B,i(q) = T_B,i-1(q) * parent_to_joint_i * Rot(axis_i, q_i),      T_B,0 = identity.
//  - Each body carries its mass (kg), its CoM in its own frame (m) and its inertia tensor about
//    its CoM in its own axes (kg m^2; off-diagonal entries are tensor entries, -int x y dm, as in
//    URDF).
//  - The end effector is a frame fixed in the last link: T_B,e = T_B,n * link_to_end_effector.
//
// Templated on the scalar so that physical parameters themselves can be differentiated
// (cast<ceres::Jet<...>>() then seed the parameters of interest).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/kinematics/spatial.hpp"

namespace aerom {

template <typename S>
struct BodyInertia {
  S mass = S(0);                                 // kg
  Vec3<S> com = Vec3<S>::Zero();                 // m, in the body's own frame
  Mat3<S> inertia = Mat3<S>::Zero();             // kg m^2, about the CoM, body axes

  template <typename T>
  BodyInertia<T> cast() const {
    return BodyInertia<T>{T(mass), com.template cast<T>(), inertia.template cast<T>()};
  }
};

template <typename S>
struct RevoluteJoint {
  Placement<S> parent_to_joint;          // joint frame in the parent link's frame at q = 0
  Vec3<double> axis = Vec3<double>::UnitZ();  // unit, in the joint (= child link) frame
  double lower = -M_PI, upper = M_PI;    // rad
  double velocity_limit = 0;             // rad/s, 0 = none given
  std::string name, child_link;

  template <typename T>
  RevoluteJoint<T> cast() const {
    return RevoluteJoint<T>{parent_to_joint.template cast<T>(), axis, lower, upper, velocity_limit,
                            name, child_link};
  }
};

template <typename S>
struct RobotModelTpl {
  std::string name;
  std::string base_link;
  BodyInertia<S> base;                   // base.com is zero by construction (frame B at the CoM)
  std::vector<RevoluteJoint<S>> joints;  // joint i+1 moves links[i]
  std::vector<BodyInertia<S>> links;
  Placement<S> link_to_end_effector;     // end-effector frame in the last link's frame
  std::string end_effector_frame;

  int nq() const { return static_cast<int>(joints.size()); }
  S totalMass() const {
    S m = base.mass;
    for (const auto& l : links) m += l.mass;
    return m;
  }

  template <typename T>
  RobotModelTpl<T> cast() const {
    RobotModelTpl<T> out;
    out.name = name;
    out.base_link = base_link;
    out.base = base.template cast<T>();
    for (const auto& j : joints) out.joints.push_back(j.template cast<T>());
    for (const auto& l : links) out.links.push_back(l.template cast<T>());
    out.link_to_end_effector = link_to_end_effector.template cast<T>();
    out.end_effector_frame = end_effector_frame;
    return out;
  }
};

using RobotModel = RobotModelTpl<double>;

/// A copy of `model` with a point payload of `mass` kg rigidly attached at the end-effector frame
/// origin, merged into the last link: mass m + m_p, CoM (m c + m_p p_e) / (m + m_p) in the link's
/// frame, inertia about the new CoM by the parallel-axis theorem. mass = 0 gives the model back.
inline RobotModel withPayload(const RobotModel& model, double mass) {
  if (!(mass >= 0) || !std::isfinite(mass)) throw std::invalid_argument("withPayload: mass must be finite and >= 0");
  if (model.links.empty()) throw std::invalid_argument("withPayload: the model has no links");
  RobotModel out = model;
  BodyInertia<double>& b = out.links.back();
  const Vec3<double> pe = model.link_to_end_effector.t;
  const double total = b.mass + mass;
  const Vec3<double> com = (b.mass * b.com + mass * pe) / total;
  auto shift = [](double m, const Vec3<double>& d) {
    return Mat3<double>(m * (d.squaredNorm() * Mat3<double>::Identity() - d * d.transpose()));
  };
  b.inertia = b.inertia + shift(b.mass, b.com - com) + shift(mass, pe - com);
  b.com = com;
  b.mass = total;
  return out;
}

}  // namespace aerom
