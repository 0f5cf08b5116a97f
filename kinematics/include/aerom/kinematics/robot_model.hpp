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
//  - The end effector is a frame fixed in a moving body b (the last link unless the robot file's
//    chosen frame sits on another): T_B,e = T_B,b * link_to_end_effector, b = endEffectorBody().
//    Joints after b move the rest of the arm, and so the base, but not the end effector.
//
// Templated on the scalar so that physical parameters themselves can be differentiated
// (cast<ceres::Jet<...>>() then seed the parameters of interest).
#pragma once

#include <cmath>
#include <optional>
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
  double velocity_limit = 0;             // rad/s, 0 = none given (URDF <limit velocity>)
  double effort_limit = 0;               // N m, 0 = none given (URDF <limit effort>)
  std::string name, child_link;

  template <typename T>
  RevoluteJoint<T> cast() const {
    return RevoluteJoint<T>{parent_to_joint.template cast<T>(), axis, lower, upper, velocity_limit, effort_limit,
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
  Placement<S> link_to_end_effector;     // end-effector frame in its body's frame
  std::string end_effector_frame;
  int end_effector_body = 0;             // the body (1..n) it is fixed to; 0: the last link

  int nq() const { return static_cast<int>(joints.size()); }
  int endEffectorBody() const { return end_effector_body > 0 ? end_effector_body : nq(); }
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
    out.end_effector_body = end_effector_body;
    return out;
  }
};

using RobotModel = RobotModelTpl<double>;

/// Principal moments (ascending) of a symmetric 3x3 tensor.
Vec3<double> principalMoments(const Mat3<double>& inertia);

/// The reach bound R (m): the sum of the chain's offsets (joint placements, link CoMs, the
/// end-effector frame). Rotations keep lengths, so for every q every body CoM and the end effector
/// lie within R of the base CoM. With zero momentum the system CoM stays put, so the base CoM
/// moves by at most 2R and the end effector stays within 3R of the base's initial position.
double reachBound(const RobotModel& model);

/// Empty when `model` is within the range of doubles, else why not. Finite parts can still add up
/// past a double along the chain (two revolute joints 1e308 m out). Rotations keep lengths, so for
/// every q each position is within the reach bound R (the sum of the chain's offsets), each
/// mass-weighted sum within M R and each inertia about any body point within sum |I_i| + M R^2.
/// Those finite, no joint angle makes the kinematics overflow, short of the few-fold sums inside a
/// formula (a robot within a small factor of the largest double). Every model the library makes
/// (the URDF loader, withPayload, withBody) passes this check.
std::string scaleProblem(const RobotModel& model);

/// A copy of `model` with a point payload of `mass` kg rigidly attached at the end-effector frame
/// origin, merged into the end effector's body (the last link unless the frame sits on another):
/// mass m + m_p, CoM (m c + m_p p_e) / (m + m_p) in the link's
/// frame, inertia about the new CoM by the parallel-axis theorem. mass = 0 gives the model back.
/// Throws std::invalid_argument for a mass that is negative or not finite, a model without links,
/// or a result too large for doubles (scaleProblem).
RobotModel withPayload(const RobotModel& model, double mass);

/// New values for one body's inertial parameters; a field left empty keeps the model's value.
/// Units and frames as in BodyInertia.
struct BodyChange {
  std::optional<double> mass;         // kg, > 0 and finite
  std::optional<Vec3<double>> com;    // m, finite; links only (the base CoM is frame B's origin)
  std::optional<Mat3<double>> inertia;  // kg m^2, finite, symmetric (to 1e-12 relative), positive definite
};

/// A copy of `model` with body `index` (0 = base, 1..n = links) changed by `change`. Throws
/// std::invalid_argument naming the index or field and the reason, or a result too large for
/// doubles (scaleProblem).
RobotModel withBody(const RobotModel& model, int index, const BodyChange& change);

}  // namespace aerom
