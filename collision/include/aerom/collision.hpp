// aerom/collision.hpp: signed distances between the robot's bodies, and between the robot and
// obstacles, with their gradients (FCL 0.7).
//
// Distance. For two convex shapes a and b, d(a, b) is the gap between them when apart (> 0) and
// minus the penetration depth when they overlap (< 0), both from FCL (GJK solver of libccd):
//  - apart: fcl::distance, closed forms for sphere-sphere, sphere-box, sphere-capsule,
//    sphere-cylinder and capsule-capsule, GJK otherwise; the nearest points p_a on a, p_b on b.
//    A GJK gap counts once the slab lower bound along its normal is within 1e-8 m of it (libccd
//    stops early where faces are parallel); else FCL's other solver, then both on b turned by
//    1e-7 rad, are asked; with none certified, the largest lower bound (docs/collision.md);
//  - overlapping: fcl::collide's contact (closed forms, ODE's box-box, libccd's MPR otherwise):
//    its depth, normal and point (p_a = p_b). MPR's depth is an estimate of the smallest
//    separating translation, not always that translation, which is all an overlap needs here:
//    a continuous measure that grows as the shapes separate. Every check "d >= margin > 0" is
//    decided on exact gaps. (FCL 0.7's own signed-distance query runs libccd's EPA on every pair
//    and can abort on an assertion for overlapping boxes and cylinders.)
// With
//     n = sign(d) (p_b - p_a) / |p_b - p_a|,
// the unit normal from a towards b (in an overlap, the contact normal), moving a's point by dp_a and b's by dp_b changes d by
//     dd = n . (dp_b - dp_a)                                                         (first order)
// wherever the nearest points are unique (almost everywhere along a motion).
//
// Frames. A self pair (two bodies of the robot) depends on q only: it is computed in the base
// frame B (robot_model.hpp), from each shape's placement T_B,body(q) * placement. A pair of a robot
// shape a and an obstacle b (placed in the inertial frame I) is computed in I, with the base pose
// T_I,B = (R, p_B) given.
//
// Gradients (DistanceGradient), with J_x(p) the 3 x n Jacobian of a point p fixed on body x, in B,
// base fixed: column j = k_j x (p - p_j) for the joints j before body x (kinematics.hpp; the base
// has none):
//   self pair:      dd/dq = n^T (J_b(p_b) - J_a(p_a)), both in B;
//   obstacle pair:  p_a,I = p_B + R p_a,B, the obstacle fixed, so with a right perturbation
//                   R -> R Exp(dtheta):
//                   dd/dq = -n_I^T R J_a(p_a,B),  dd/dtheta = n_I^T R [p_a,B]x,  dd/dp_B = -n_I^T.
//
// Pairs (CollisionModel::pairs): every two shapes on bodies that are not adjacent (body i and body
// i + 1 share joint i + 1, which keeps them in contact by design; the base is body 0), and every
// robot shape with every obstacle. planning/ removes the pairs a case ignores.
//
// Culling. Each shape has a bounding sphere about its placement origin, and (boxes, cylinders,
// capsules) an enclosing capsule (a box's along its longest edge). Where the spheres are farther
// apart than `exact_below`, the lower bound |c_a - c_b| - r_a - r_b is reported instead of FCL's
// distance; else where the capsules are (their distance by FCL's closed form), that distance
// (PairDistance::bound_only; d >= the bound). It decides every question "is d >= margin" with
// margin <= exact_below exactly, and saves the GJK call. Computing every pair, the pairs of two
// bodies (or a body and an obstacle) are first culled together, by a sphere about all of each
// body's shapes: where those are farther apart than exact_below, each pair reports that bound.
//
// Shapes: box, cylinder, capsule, sphere (BodyShape, kinematics/geometry.hpp), and a mesh through
// its convex hull: the file read by Assimp (STL, OBJ, COLLADA, ...; node transforms applied, a
// COLLADA <up_axis> not (as ROS reads meshes), the URDF scale), the hull by Qhull, the distance to it by FCL's Convex. A mesh that cannot be read or
// has no hull of volume is refused (std::invalid_argument naming the shape and the file).
//
// Ownership: a CollisionModel is constant once built and shared by all threads (its FCL geometries
// are immutable); each thread has its own CollisionData.
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "aerom/kinematics.hpp"

namespace aerom {

/// The sizes a collision shape may have (m): FCL's GJK and EPA lose their digits far from the metre
/// scale, below a micrometre or beyond 10 km.
constexpr double kMinShapeSize = 1e-6, kMaxShapeSize = 1e4;

/// The triangles of a mesh file in its shape frame (m), read as the collision hull's vertices are
/// (Assimp; the scene's node transforms applied, a COLLADA <up_axis> not, its <unit> yes), each
/// vertex times `scale` (the URDF's): what the views draw. Throws std::invalid_argument naming
/// the file (unreadable, no triangles, a vertex not finite, a scale factor zero or not finite). A
/// mirroring scale (a negative factor) keeps the triangles wound counter-clockwise from outside.
std::vector<std::array<Vec3<double>, 3>> readMeshTriangles(const std::string& path, const Vec3<double>& scale);

/// A fixed obstacle: shape.placement is its pose in the inertial frame; shape.body is -1.
struct Obstacle {
  std::string name;
  BodyShape shape;
};

struct CollisionPair {
  int shape_a = 0;        // robot shape index
  int shape_b = 0;        // robot shape index, or obstacle index when `obstacle`
  bool obstacle = false;
  int body_a = 0, body_b = 0;  // bodies (0 = base); body_b = -1 for an obstacle
  std::string name;       // "link2:cylinder#0 / base_link:box#0", "link6:sphere#1 / obstacle 'shelf'"
};

class CollisionModel {
 public:
  /// Shapes of the robot (LoadedRobot::collisions) and obstacles; throws std::invalid_argument for
  /// a mesh that cannot be read or hulled, a shape on a body the model does not have, or a size
  /// outside [1e-6, 1e4] m.
  CollisionModel(const RobotModel& model, std::vector<BodyShape> shapes, std::vector<Obstacle> obstacles = {});

  const std::vector<BodyShape>& shapes() const { return shapes_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const std::vector<CollisionPair>& pairs() const { return pairs_; }
  bool hasObstaclePairs() const;
  /// The same model with only the pairs whose `keep` entry is true (geometries shared).
  CollisionModel restricted(const std::vector<bool>& keep) const;

  // Internal: FCL geometries and bounding radii, one per shape then one per obstacle.
  struct Geometry;
  const std::vector<std::shared_ptr<const Geometry>>& geometries() const { return geometries_; }
  // The pairs of each two bodies (or a body and an obstacle), in the order of their first pair,
  // with a sphere about all of the shapes of each side (center in the body's frame, or the
  // inertial one for an obstacle), which culls them together (Culling); the refine's collision
  // rows are one per group and window.
  struct PairGroup {
    int body_a = 0;
    int body_b = 0;  // -1: an obstacle
    Vec3<double> center_a = Vec3<double>::Zero(), center_b = Vec3<double>::Zero();
    double radius_a = 0, radius_b = 0;
    std::vector<int> pairs;
  };
  const std::vector<PairGroup>& pairGroups() const { return groups_; }

 private:
  void groupPairs();
  std::vector<BodyShape> shapes_;
  std::vector<Obstacle> obstacles_;
  std::vector<CollisionPair> pairs_;
  std::vector<std::shared_ptr<const Geometry>> geometries_;
  std::vector<PairGroup> groups_;
};

/// One pair's distance (m) and witness points, in B for a self pair and in I for an obstacle pair.
struct PairDistance {
  double distance = std::numeric_limits<double>::infinity();
  Vec3<double> point_a = Vec3<double>::Zero(), point_b = Vec3<double>::Zero();
  Vec3<double> normal = Vec3<double>::Zero();  // n above; zero when bound_only or undefined
  bool bound_only = false;                     // the bounding-sphere lower bound, not FCL's value
};

/// Per-thread workspace.
struct CollisionData {
  CollisionData(const RobotModel& model, const CollisionModel& collision);
  KinematicsData kinematics;
  std::vector<Placement<double>> shape_in_base;  // T_B,shape for every robot shape
  std::vector<PairDistance> pairs;               // one per CollisionModel::pairs()
  std::vector<char> culled;                      // computeDistances' workspace, one per pair
};

/// Bounds of each pair's distance from the configuration of the call before, in a scan along one
/// motion or over the iterates of a solve: a lower bound of the distance then (FCL's, less
/// kDistanceCertificate, 1e-8 m, by which it may exceed the true one; or the bound that stood in
/// for it) less how far each of the two shapes can have moved since. A shape's points lie within
/// its bounding radius r of its placement origin, so none moves by more than |t' - t| +
/// r |R' - R|_F between placements (R, t) and (R', t'); and a distance changes by no more than its
/// two shapes' points move (the signed distance of two convex shapes is the largest gap between
/// their support planes over all directions, and each gap changes by at most that). Given to
/// computeDistances (every pair: no `only`), it is one more lower bound of Culling, tight where
/// the configurations come close, and each call leaves its own: the shapes' placements and every
/// pair's lower bound (-inf after an overlap, whose depth is an estimate). Its size is the shapes'
/// placements and one number per pair.
struct DistanceAnchors {
  std::vector<Placement<double>> shapes;  // every robot shape's T_B,shape at the call before
  Placement<double> base;                 // T_I,B then (obstacle pairs are in I)
  std::vector<double> lower;              // per pair, a lower bound of its distance then (m)
};

/// Distances of every pair at joint angles q (rad) and base pose T_I,B (R, p_B) (used by obstacle
/// pairs only). `exact_below` (m): see Culling above. `only` (optional): the pair indices to
/// compute; the other entries of data.pairs are left as they were. `anchors` (optional, not with
/// `only`): the bounds of DistanceAnchors, taken and left. Runs bodyPlacements(q) (the inertias are not
/// needed). A q or base pose that is not finite gives NaN distances (bound_only), without FCL or
/// the kinematics.
void computeDistances(const RobotModel& model, const CollisionModel& collision, CollisionData& data,
                      const VecX<double>& q, const Placement<double>& base_pose,
                      double exact_below = std::numeric_limits<double>::infinity(),
                      const std::vector<int>* only = nullptr, DistanceAnchors* anchors = nullptr);

/// The smallest distance in data.pairs (inf without pairs) and its pair index (-1 without pairs).
std::pair<double, int> minimumDistance(const CollisionData& data);

struct DistanceGradient {
  Eigen::RowVectorXd dq;                                        // 1 x n
  Eigen::RowVector3d dtheta = Eigen::RowVector3d::Zero();       // obstacle pairs: base attitude
  Eigen::RowVector3d dposition = Eigen::RowVector3d::Zero();    // obstacle pairs: base position
};

/// The gradient of pair `pair`'s distance (header comment). Requires computeDistances at the same q
/// and base pose, with that pair computed exactly (not bound_only); throws std::invalid_argument
/// otherwise.
DistanceGradient distanceGradient(const RobotModel& model, const CollisionModel& collision, const CollisionData& data,
                                  int pair, const Placement<double>& base_pose);

}  // namespace aerom
