// aerom/kinematics/geometry.hpp: the shapes of the robot's bodies, for drawing it.
//
// A shape is attached to one body of the model (0 = the base, 1..n = the links) at a placement in
// that body's frame (base frame B at the base CoM, link frame i at joint i; robot_model.hpp), so
// its pose in the inertial frame is T_I,B(t) * T_B,body(q) * placement. Lengths in m.
//   - Box:      `size` = full edge lengths along the shape's x, y, z.
//   - Cylinder: `radius`, `length` along the shape's z, centred on its origin (URDF convention).
//   - Capsule:  a cylinder of `radius` and `length` with hemispherical caps at z = +-length/2.
//   - Sphere:   `radius`.
//   - Mesh:     `mesh` (the file, resolved against the URDF's folder), `size` = the URDF scale
//               (each factor nonzero; a negative one mirrors the mesh).
// Colours are RGBA in [0, 1].
//
// Where they come from (loadRobotUrdf*, urdf.hpp): every URDF <visual> of a link, and of the links
// fixed to it (merged into the body as their inertia is); a URDF `material` gives the colour. A
// body with no <visual> is drawn as its <collision> shapes (`stand_in` true, `link` kept: what the
// distance checks see), in the stand-ins' colours; a body with neither gets a stand-in
// (`stand_in` true, `link` empty), so that any robot file can be drawn:
//   - a link: a capsule from its joint to the next joint (the last link: to the end effector), of
//     radius 2.5 % of the robot's reach bound (a sphere when the two points coincide);
//   - the base: the box whose inertia the base has. A uniform box of mass m and edges a, b, c has
//     principal moments m (b^2 + c^2) / 12, ...; so a^2 = 6 (I2 + I3 - I1) / m and so on, about the
//     principal axes. A tensor that breaks the triangle inequality gives a negative square: that
//     edge is drawn at 1 % of the longest one.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "aerom/kinematics/robot_model.hpp"

namespace aerom {

struct BodyShape {
  enum class Kind { Box, Cylinder, Capsule, Sphere, Mesh };
  Kind kind = Kind::Box;
  int body = 0;                                  // 0 = base, 1..n = link i
  std::string link;                              // the URDF link it belongs to ("" for a stand-in)
  Placement<double> placement;                   // shape frame in the body frame
  Vec3<double> size = Vec3<double>::Zero();      // box edges (m); mesh scale
  double radius = 0, length = 0;                 // m
  std::string mesh;                              // mesh file path
  Eigen::Vector4d rgba{0.6, 0.6, 0.6, 1.0};
  bool stand_in = false;
};

/// "box", "cylinder", "capsule", "sphere", "mesh".
const char* shapeKindName(BodyShape::Kind kind);

/// `shapes` with a stand-in added for every body of `model` that has none (see the header comment);
/// with `base_box` false, for the links only (the collision geometry: the inertia box of a UAV,
/// whose inertia its rotors and arms dominate, is no proxy for its solid).
std::vector<BodyShape> withStandIns(const RobotModel& model, std::vector<BodyShape> shapes, bool base_box = true);

/// `visuals` with, for every body of `model` that has none, copies of its shapes in `collisions`
/// (URDF <collision> shapes, not stand-ins), marked `stand_in`, in the stand-ins' colours.
std::vector<BodyShape> withCollisionShapesDrawn(const RobotModel& model, std::vector<BodyShape> visuals,
                                                const std::vector<BodyShape>& collisions);

}  // namespace aerom
