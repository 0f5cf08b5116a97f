#include "aerom/kinematics/geometry.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace aerom {

const char* shapeKindName(BodyShape::Kind kind) {
  switch (kind) {
    case BodyShape::Kind::Box: return "box";
    case BodyShape::Kind::Cylinder: return "cylinder";
    case BodyShape::Kind::Capsule: return "capsule";
    case BodyShape::Kind::Sphere: return "sphere";
    case BodyShape::Kind::Mesh: return "mesh";
  }
  return "?";
}

namespace {

// The colour of a body drawn without a <visual>: the base grey, the links orange and blue in turn
// (alternating colours tell neighbouring links apart).
Eigen::Vector4d standInColour(int body) {
  if (body == 0) return Eigen::Vector4d(0.45, 0.47, 0.50, 1.0);
  return body % 2 ? Eigen::Vector4d(0.85, 0.45, 0.15, 1.0) : Eigen::Vector4d(0.20, 0.45, 0.80, 1.0);
}

// The box whose inertia the base has, about the base's principal axes (header comment).
BodyShape inertiaBox(const BodyInertia<double>& base) {
  Eigen::SelfAdjointEigenSolver<Mat3<double>> eig(base.inertia);
  Mat3<double> axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  const Vec3<double> I = eig.eigenvalues();
  Vec3<double> edge;
  for (int k = 0; k < 3; ++k) {
    const double square = 6.0 * (I.sum() - 2.0 * I(k)) / base.mass;
    edge(k) = square > 0 ? std::sqrt(square) : 0.0;
  }
  const double longest = edge.maxCoeff();
  for (int k = 0; k < 3; ++k) edge(k) = std::max(edge(k), 0.01 * longest);
  BodyShape box;
  box.kind = BodyShape::Kind::Box;
  box.body = 0;
  box.placement.R = axes;
  box.size = edge;
  // Translucent: a UAV's inertia comes from its rotors and arms, so the box of its inertia is far
  // larger than its body, and an opaque one hides the arm that moves inside it.
  box.rgba = standInColour(0);
  box.rgba[3] = 0.3;
  box.stand_in = true;
  return box;
}

// A capsule from `from` to `to` (link frame), or a sphere where they coincide.
BodyShape capsule(int body, const Vec3<double>& from, const Vec3<double>& to, double radius) {
  BodyShape c;
  c.body = body;
  c.radius = radius;
  c.stand_in = true;
  c.rgba = standInColour(body);
  const Vec3<double> d = to - from;
  const double length = d.norm();
  c.placement.t = 0.5 * (from + to);
  if (!(length > 1e-9 * radius)) {
    c.kind = BodyShape::Kind::Sphere;
    return c;
  }
  c.kind = BodyShape::Kind::Capsule;
  c.length = length;
  // Rotate the shape's z onto d.
  c.placement.R = Eigen::Quaterniond::FromTwoVectors(Vec3<double>::UnitZ(), d / length).toRotationMatrix();
  return c;
}

}  // namespace

std::vector<BodyShape> withStandIns(const RobotModel& model, std::vector<BodyShape> shapes, bool base_box) {
  const int n = model.nq();
  std::vector<bool> drawn(n + 1, false);
  for (const auto& s : shapes)
    if (s.body >= 0 && s.body <= n) drawn[s.body] = true;
  if (!drawn[0] && base_box) shapes.push_back(inertiaBox(model.base));
  const double radius = 0.025 * reachBound(model);
  for (int i = 1; i <= n; ++i) {
    if (drawn[i]) continue;
    // To the next joint, or for the last link to the end effector when it is fixed there (else its
    // CoM, twice: a link's CoM lies inside it).
    const Vec3<double> to = i < n                            ? model.joints[i].parent_to_joint.t
                            : model.endEffectorBody() == n ? model.link_to_end_effector.t
                                                           : Vec3<double>(2 * model.links[n - 1].com);
    shapes.push_back(capsule(i, Vec3<double>::Zero(), to, radius));
  }
  return shapes;
}

std::vector<BodyShape> withCollisionShapesDrawn(const RobotModel& model, std::vector<BodyShape> visuals,
                                                const std::vector<BodyShape>& collisions) {
  const int n = model.nq();
  std::vector<bool> drawn(n + 1, false);
  for (const auto& s : visuals)
    if (s.body >= 0 && s.body <= n) drawn[s.body] = true;
  for (const auto& c : collisions) {
    if (c.body < 0 || c.body > n || drawn[c.body] || c.stand_in) continue;
    BodyShape s = c;
    s.stand_in = true;
    s.rgba = standInColour(c.body);
    visuals.push_back(std::move(s));
  }
  return visuals;
}

}  // namespace aerom
