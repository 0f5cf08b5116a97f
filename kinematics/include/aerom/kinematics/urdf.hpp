// aerom/kinematics/urdf.hpp: build a RobotModel from a URDF file (urdfdom).
//
// What a valid AEROM URDF is:
//  - The root link is the UAV base (body 0). Its <inertial> origin may be offset and rotated: the
//    base frame B is the root link frame translated to the base CoM (axes unchanged); every
//    placement is re-expressed accordingly.
//  - A floating joint from a bare root link (no mass, no shapes, no other joint: the "world" of
//    a simulator's file) is the base's own freedom: its child is taken as the root, and the bare
//    link and the joint's origin are dropped (a warning). Locked, it is a fixed joint instead.
//  - From the root, one serial chain of revolute (or continuous) joints. Fixed joints, and the
//    joints RobotLoadOptions::locked_joints names (at their zero position), are merged into their
//    parent (mass, CoM and inertia combined by the parallel-axis theorem; their frames kept as named
//    frames). Any other joint type, a mimic joint, or a link with two children that both lead to
//    moving joints (a branching tree), is an error.
//  - End effector: LoadOptions::end_effector names a moving link or a merged fixed frame on any
//    moving link (a camera mid-arm: RobotModel::end_effector_body). Default: the leaf of the
//    fixed-joint chain hanging from the last moving link (its "tip" frame, e.g. `tool0`), or the
//    last link's own frame if it has no fixed child. A frame on the base is refused.
//
//  - Drawing: every <visual> (box, cylinder, sphere, mesh; origin; material colour) goes to
//    LoadedRobot::visuals, attached to the body its link is merged into; a body that has none is
//    drawn as its <collision> shapes, or else as a stand-in (geometry.hpp). Mesh files are named,
//    not read.
//  - Collision: every <collision> (box, cylinder, sphere, mesh; origin) goes to
//    LoadedRobot::collisions the same way, with the drawing's capsule for a link that has none, so
//    that every link takes part in the distance checks (aerom/collision.hpp) of any robot file; a
//    base without <collision> has no solid (its inertia box is no proxy for a UAV's).
//
// Validation (every message names the file, the link and the values):
//  - errors: unreadable file, malformed XML, no revolute joint, branching, unsupported joint type,
//    a link that is the child of two joints (a loop), a link the joints do not connect to the root
//    (its mass would be left out), the base with mass <= 0, a moving link with mass < 0 or with
//    mass 0 and an inertia (a massless link, no <inertial> or mass 0 with no inertia over it and
//    its fixed links, is accepted with a warning: it moves its successors and adds nothing), a non-finite number
//    (given, or made by composing placements and merging fixed links), an inertia tensor that is
//    not positive definite, a zero joint axis, a joint's velocity or effort limit negative or not
//    finite (both are kept: RevoluteJoint::velocity_limit, effort_limit), a visual size that is not finite and > 0, a colour
//    outside [0, 1], a mesh given by a URI other than file:// or package:// (resolved through
//    ROS_PACKAGE_PATH: each entry the package's folder or one holding it);
//  - warnings (errors with LoadOptions::strict): principal moments that break the triangle
//    inequality (I1 + I2 >= I3), which no rigid body has (the paper's links 2, 4 and 5 do); a
//    massless moving link; a floating joint from a bare root, dropped; a package:// mesh whose
//    package is in no folder of ROS_PACKAGE_PATH (kept as its URI: the model does not need it, and
//    what reads it, the distance checks or the 3D views, fails there naming it, as for a missing file).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/kinematics/geometry.hpp"
#include "aerom/kinematics/robot_model.hpp"

namespace aerom {

struct RobotLoadOptions {
  bool strict = false;           // the warnings (triangle inequality, massless links) become errors
  std::string end_effector;      // link or frame name; empty = default (see above)
  // Joints held fixed at their zero position (any type: the joint's origin alone places its
  // child, merged like a fixed joint's): the joints off the arm, such as a multirotor's spinning
  // rotors or a gripper's fingers, so that the rest is one serial chain. Each name must be a joint
  // of the robot, once.
  std::vector<std::string> locked_joints;
};

/// A URDF that cannot be turned into a valid model. what() names the file, field and reason.
class RobotLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadedRobot {
  RobotModel model;
  std::vector<std::string> warnings;  // physical-plausibility findings, each naming link and values
  std::vector<std::string> frames;    // every link or merged frame name, in chain order
  std::vector<BodyShape> visuals;     // the drawing: <visual> shapes and stand-ins (geometry.hpp)
  std::vector<BodyShape> collisions;  // the solid: <collision> shapes and link stand-ins (geometry.hpp)
};

LoadedRobot loadRobotUrdfFile(const std::string& path, const RobotLoadOptions& options = {});
LoadedRobot loadRobotUrdfString(const std::string& xml, const std::string& source_name,
                                const RobotLoadOptions& options = {});

}  // namespace aerom
