// Signed distances (FCL) against closed forms, their gradients against central differences, the
// pair list, and the URDF's <collision> shapes.
#include <gtest/gtest.h>

#include <limits>

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>

#include "aerom/collision.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

// A base and two links turning about z, each link a unit-length bar along x; no geometry, so the
// shapes are what each test gives.
const char* kThreeBodyUrdf = R"(<robot name="three">
  <link name="b"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="0.8"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/></joint>
  <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="l2"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
</robot>)";

BodyShape sphereAt(int body, const Vec3<double>& c, double r) {
  BodyShape s;
  s.kind = BodyShape::Kind::Sphere;
  s.body = body;
  s.radius = r;
  s.placement.t = c;
  return s;
}

Obstacle obstacle(const std::string& name, BodyShape s) {
  s.body = -1;
  return Obstacle{name, std::move(s)};
}

// The distance of the only pair of a model with one robot shape on the base and one obstacle,
// the base at the identity.
PairDistance onePair(const RobotModel& m, const BodyShape& robot_shape, const BodyShape& other) {
  CollisionModel cm(m, {robot_shape}, {obstacle("o", other)});
  EXPECT_EQ(cm.pairs().size(), 1u);
  CollisionData data(m, cm);
  computeDistances(m, cm, data, VecX<double>::Zero(m.nq()), Placement<double>::Identity());
  return data.pairs[0];
}

// FCL's tolerance: GJK/EPA converge to the request's distance_tolerance (1e-9 m); 1e-7 m leaves
// room for the polytope's last step (EPA refines a polytope, not the exact surface).
constexpr double kFclTol = 1e-7;

TEST(Collision, SphereSphereApartAndOverlapping) {
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  const PairDistance apart = onePair(m, sphereAt(0, {0, 0, 0}, 0.3), sphereAt(-1, {1, 0.5, 0}, 0.2));
  EXPECT_NEAR(apart.distance, std::hypot(1.0, 0.5) - 0.5, kFclTol);
  EXPECT_NEAR((apart.point_a - Vec3<double>(1, 0.5, 0).normalized() * 0.3).norm(), 0, 1e-6);
  const PairDistance overlap = onePair(m, sphereAt(0, {0, 0, 0}, 0.3), sphereAt(-1, {0.4, 0, 0}, 0.2));
  EXPECT_NEAR(overlap.distance, -0.1, kFclTol);
  EXPECT_NEAR((overlap.normal - Vec3<double>::UnitX()).norm(), 0, 1e-6);  // from a towards b
}

TEST(Collision, BoxAndCapsuleAgainstClosedForms) {
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  BodyShape box;
  box.kind = BodyShape::Kind::Box;
  box.size = Vec3<double>(0.6, 0.4, 0.2);
  // A sphere over the box's +x face, and one off its corner region (the nearest point is a corner).
  EXPECT_NEAR(onePair(m, box, sphereAt(-1, {0.8, 0.1, 0.05}, 0.1)).distance, 0.8 - 0.3 - 0.1, kFclTol);
  EXPECT_NEAR(onePair(m, box, sphereAt(-1, {0.5, 0.4, 0.3}, 0.1)).distance,
              Vec3<double>(0.2, 0.2, 0.2).norm() - 0.1, kFclTol);
  // Two crossed capsules, 0.5 m apart along z: the segments' distance minus both radii.
  BodyShape cap;
  cap.kind = BodyShape::Kind::Capsule;
  cap.radius = 0.05;
  cap.length = 1.0;
  BodyShape crossed = cap;
  crossed.placement.t = Vec3<double>(0, 0, 0.5);
  crossed.placement.R = Eigen::AngleAxisd(M_PI / 2, Vec3<double>::UnitX()).toRotationMatrix();
  cap.placement.R = Eigen::AngleAxisd(M_PI / 2, Vec3<double>::UnitY()).toRotationMatrix();
  EXPECT_NEAR(onePair(m, cap, crossed).distance, 0.5 - 0.1, kFclTol);
  // A box and a box apart along y, rotated 90 deg about y (their y extents are unchanged).
  BodyShape far = box;
  far.placement.t = Vec3<double>(0.1, 1.0, 0);
  far.placement.R = Eigen::AngleAxisd(M_PI / 2, Vec3<double>::UnitY()).toRotationMatrix();
  EXPECT_NEAR(onePair(m, box, far).distance, 1.0 - 0.2 - 0.2, kFclTol);
  // A cylinder (z axis) and a sphere beside its side.
  BodyShape cyl;
  cyl.kind = BodyShape::Kind::Cylinder;
  cyl.radius = 0.1;
  cyl.length = 0.8;
  EXPECT_NEAR(onePair(m, cyl, sphereAt(-1, {0.3, 0.3, 0.2}, 0.05)).distance, std::hypot(0.3, 0.3) - 0.15, kFclTol);
}

// GJK (libccd in FCL 0.7) stops early where faces are parallel: two unit boxes 3 m apart along y
// measured 3.1623 m (FCL issue 508), coaxial cylinders end to end sqrt(d^2 + (r_a + r_b)^2), and
// axis-aligned boxes up to metres too far. The distance is certified against the slab bound along
// its normal (collision.cpp), within 1e-8 m.
TEST(Collision, ParallelFacesAreMeasuredExactly) {
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  constexpr double kCertificate = 1e-8;  // m, collision.cpp's kDistanceCertificate
  BodyShape unit;
  unit.kind = BodyShape::Kind::Box;
  unit.size = Vec3<double>(1, 1, 1);
  BodyShape apart = unit;
  apart.placement.t = Vec3<double>(0, 4, 0);
  EXPECT_NEAR(onePair(m, unit, apart).distance, 3.0, kCertificate);
  apart.placement.t = Vec3<double>(0, 0, 4);
  EXPECT_NEAR(onePair(m, unit, apart).distance, 3.0, kCertificate);
  BodyShape lower, upper;
  lower.kind = upper.kind = BodyShape::Kind::Cylinder;
  lower.radius = 0.04;
  lower.length = 0.16;
  upper.radius = 0.03;
  upper.length = 0.12;
  upper.placement.t = Vec3<double>(0, 0, 0.08 + 0.30 + 0.06);
  EXPECT_NEAR(onePair(m, lower, upper).distance, 0.30, kCertificate);
  // Boxes in axis-aligned placements (turned by multiples of 90 deg, centres on a coarse grid),
  // against the closed form: the norm of the per-axis gaps of their axis-aligned extents.
  std::mt19937 rng(7);
  const std::array<Vec3<double>, 3> sizes{Vec3<double>(0.3, 0.2, 0.1), Vec3<double>(1, 1, 1), Vec3<double>(0.05, 0.6, 0.2)};
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    BodyShape a = unit, b = unit;
    a.size = sizes[rng() % 3];
    b.size = sizes[rng() % 3];
    for (int axis = 0; axis < 3; ++axis)
      b.placement.R = b.placement.R * Eigen::AngleAxisd((rng() % 4) * M_PI / 2, Vec3<double>::Unit(axis)).toRotationMatrix();
    for (int axis = 0; axis < 3; ++axis) b.placement.t(axis) = 0.25 * (static_cast<int>(rng() % 17) - 8);
    const Vec3<double> half_b = (b.placement.R.cwiseAbs() * b.size) / 2;
    Vec3<double> gaps;
    for (int axis = 0; axis < 3; ++axis)
      gaps(axis) = std::max(0.0, std::abs(b.placement.t(axis)) - a.size(axis) / 2 - half_b(axis));
    if (!(gaps.norm() > 1e-3)) continue;  // overlapping or touching: an overlap's depth is MPR's estimate
    EXPECT_NEAR(onePair(m, a, b).distance, gaps.norm(), kCertificate) << "trial " << trial;
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

TEST(Collision, JointsOrABasePoseThatAreNotFiniteGiveNaNDistancesWithoutFcl) {
  // FCL's GJK (libccd) asserts on non-finite placements, which aborted a plan whose refine had
  // stepped to NaN control points: the distances are NaN instead.
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  BodyShape box;
  box.kind = BodyShape::Kind::Box;
  box.size = Vec3<double>(0.2, 0.1, 0.3);
  BodyShape on_base = box, on_l2 = box;
  on_base.body = 0;
  on_l2.body = 2;
  on_l2.placement.t = Vec3<double>(1, 0, 0);
  CollisionModel cm(m, {on_base, on_l2}, {obstacle("crate", [&] {
                      BodyShape b = box;
                      b.placement.t = Vec3<double>(3, 0.2, 0);
                      return b;
                    }())});
  ASSERT_EQ(cm.pairs().size(), 3u);
  CollisionData data(m, cm);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  computeDistances(m, cm, data, VecX<double>::Zero(m.nq()), Placement<double>::Identity());
  for (const PairDistance& d : data.pairs) EXPECT_TRUE(std::isfinite(d.distance));
  VecX<double> q = VecX<double>::Zero(m.nq());
  q[0] = nan;
  computeDistances(m, cm, data, q, Placement<double>::Identity());
  for (const PairDistance& d : data.pairs) EXPECT_TRUE(std::isnan(d.distance));
  Placement<double> base = Placement<double>::Identity();
  base.t.x() = nan;
  computeDistances(m, cm, data, VecX<double>::Zero(m.nq()), base);
  for (const PairDistance& d : data.pairs) EXPECT_TRUE(std::isnan(d.distance));
}

TEST(Collision, PairsSkipAdjacentBodiesAndCoverObstacles) {
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  CollisionModel cm(m, {sphereAt(0, {0, 0, 0}, 0.1), sphereAt(1, {0.5, 0, 0}, 0.1), sphereAt(2, {0.5, 0, 0}, 0.1),
                        sphereAt(2, {1, 0, 0}, 0.1)},
                    {obstacle("wall", sphereAt(-1, {3, 0, 0}, 0.5))});
  // Base-l2 twice (two shapes on l2), then each of the four shapes with the obstacle.
  ASSERT_EQ(cm.pairs().size(), 6u);
  EXPECT_EQ(cm.pairs()[0].name, "b:sphere#0 / l2:sphere#0");
  EXPECT_EQ(cm.pairs()[1].name, "b:sphere#0 / l2:sphere#1");
  for (int k = 2; k < 6; ++k) EXPECT_TRUE(cm.pairs()[k].obstacle);
  EXPECT_EQ(cm.pairs()[5].name, "l2:sphere#1 / obstacle 'wall'");
  const CollisionModel only_first = cm.restricted({true, false, false, false, false, false});
  ASSERT_EQ(only_first.pairs().size(), 1u);
  // A mesh that cannot be read is refused, naming the shape and the file.
  BodyShape mesh;
  mesh.kind = BodyShape::Kind::Mesh;
  mesh.body = 1;
  mesh.mesh = "/nonexistent/arm.stl";
  mesh.size = Vec3<double>::Ones();
  try {
    CollisionModel bad(m, {mesh});
    FAIL() << "a missing mesh was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("l1:mesh#0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/nonexistent/arm.stl"), std::string::npos) << e.what();
  }
}

// A binary STL of triangles (float coordinates).
void writeStl(const std::string& path, const std::vector<std::array<Vec3<double>, 3>>& triangles) {
  std::ofstream out(path, std::ios::binary);
  const char header[80] = "aerom test mesh";
  out.write(header, 80);
  const std::uint32_t count = static_cast<std::uint32_t>(triangles.size());
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : triangles) {
    float v[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) v[3 + 3 * k + c] = static_cast<float>(t[k][c]);
    out.write(reinterpret_cast<const char*>(v), sizeof v);
    const std::uint16_t attributes = 0;
    out.write(reinterpret_cast<const char*>(&attributes), 2);
  }
}

// A unit cube's 12 triangles, with a dent: a pyramid pushed into its +x face (the mesh is not
// convex; its hull is the cube).
std::vector<std::array<Vec3<double>, 3>> dentedCube() {
  std::vector<std::array<Vec3<double>, 3>> t;
  const auto c = [](int i) { return Vec3<double>(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5); };
  const int faces[5][4] = {{0, 2, 6, 4}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};  // all but +x
  for (const auto& f : faces) {
    t.push_back({c(f[0]), c(f[1]), c(f[2])});
    t.push_back({c(f[0]), c(f[2]), c(f[3])});
  }
  const Vec3<double> dent(0.1, 0, 0);  // inside the cube
  const int px[4] = {1, 5, 7, 3};
  for (int k = 0; k < 4; ++k) t.push_back({c(px[k]), c(px[(k + 1) % 4]), dent});
  return t;
}

TEST(Collision, MeshesTakePartThroughTheirConvexHull) {
  const std::string path = ::testing::TempDir() + "/aerom_dented_cube.stl";
  writeStl(path, dentedCube());
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  BodyShape mesh;
  mesh.kind = BodyShape::Kind::Mesh;
  mesh.mesh = path;
  mesh.size = Vec3<double>(0.6, 0.4, 0.2);  // the URDF scale: a 0.6 x 0.4 x 0.2 box
  BodyShape box;
  box.kind = BodyShape::Kind::Box;
  box.size = mesh.size;
  // Beside the dented face (+x), over a face, and off a corner: as far as from the box itself.
  for (const Vec3<double>& c : {Vec3<double>(0.8, 0.05, 0.0), Vec3<double>(0.1, 0.0, 0.5), Vec3<double>(0.5, 0.4, 0.3)}) {
    const double expected = onePair(m, box, sphereAt(-1, c, 0.1)).distance;
    EXPECT_NEAR(onePair(m, mesh, sphereAt(-1, c, 0.1)).distance, expected, kFclTol) << c.transpose();
  }
  // An overlap is found too.
  EXPECT_LT(onePair(m, mesh, sphereAt(-1, Vec3<double>(0.3, 0, 0), 0.1)).distance, 0.0);
}

// A COLLADA box of 0.1 x 0.1 x 1 m, long along the file's z, with the given <up_axis> and <unit>
// (metres per file unit; the coordinates written in those units).
void writeColladaBox(const std::string& path, const std::string& up_axis, double metres_per_unit) {
  std::ostringstream pos, idx;
  for (int x : {-1, 1})
    for (int y : {-1, 1})
      for (int z : {-1, 1}) pos << x * 0.05 / metres_per_unit << ' ' << y * 0.05 / metres_per_unit << ' ' << z * 0.5 / metres_per_unit << ' ';
  for (int i : {0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3}) idx << i << ' ';
  std::ofstream f(path);
  f << R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter=")" << metres_per_unit << R"("/><up_axis>)" << up_axis << R"(</up_axis></asset>
  <library_geometries><geometry id="box"><mesh>
    <source id="p"><float_array id="pa" count="24">)" << pos.str() << R"(</float_array>
      <technique_common><accessor source="#pa" count="8" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="12"><input semantic="VERTEX" source="#v" offset="0"/><p>)" << idx.str() << R"(</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#box"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>)";
}

// A COLLADA mesh is taken in its file's coordinates, as ROS reads it (RViz drops the rotation Assimp
// adds for <up_axis>, MoveIt's geometric_shapes clears it): a Z_UP file, what Blender and CAD
// exporters write, is not turned by -90 deg about x. Its <unit> still scales it.
TEST(Collision, ColladaMeshesKeepTheirFileAxesAndUnits) {
  const RobotModel m = loadRobotUrdfString(kThreeBodyUrdf, "three").model;
  BodyShape box;
  box.kind = BodyShape::Kind::Box;
  box.size = Vec3<double>(0.1, 0.1, 1.0);
  const Vec3<double> above(0, 0, 0.8), beside(0, 0.4, 0);  // a sphere of 0.1 m at each
  for (const auto& [up, unit] : {std::pair<std::string, double>{"Z_UP", 1.0}, {"Y_UP", 1.0}, {"Z_UP", 0.001}}) {
    const std::string path = ::testing::TempDir() + "/aerom_box_" + up + "_" + std::to_string(unit) + ".dae";
    writeColladaBox(path, up, unit);
    BodyShape mesh;
    mesh.kind = BodyShape::Kind::Mesh;
    mesh.mesh = path;
    mesh.size = Vec3<double>::Ones();
    for (const Vec3<double>& c : {above, beside})
      EXPECT_NEAR(onePair(m, mesh, sphereAt(-1, c, 0.1)).distance, onePair(m, box, sphereAt(-1, c, 0.1)).distance, kFclTol)
          << up << ", " << unit << " m per unit, sphere at " << c.transpose();
  }
}

// A negative URDF mesh scale mirrors the mesh (URDFs draw left and right parts from one file): the
// distances are the mirror image's, and the drawn triangles still wind counter-clockwise from
// outside.
TEST(Collision, AMirroringMeshScaleMirrorsTheMesh) {
  const std::string path = ::testing::TempDir() + "/aerom_tet.stl";
  const Vec3<double> o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  writeStl(path, {{o, y, x}, {o, x, z}, {o, z, y}, {x, y, z}});  // outward: the corner tetrahedron
  const std::string urdf = std::string(R"(<robot name="m"><link name="b"><inertial><mass value="5"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="0.8"/></inertial>
      <collision><geometry><mesh filename=")") + path + R"(" scale="-0.5 1 1"/></geometry></collision></link>
    <joint name="j1" type="continuous"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/></joint>
    <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  </robot>)";
  const LoadedRobot robot = loadRobotUrdfString(urdf, "mirrored");
  ASSERT_FALSE(robot.collisions.empty());
  ASSERT_EQ(robot.collisions[0].kind, BodyShape::Kind::Mesh);  // l1's stand-in follows
  EXPECT_EQ(robot.collisions[0].size, Vec3<double>(-0.5, 1, 1));
  // The mirrored tetrahedron spans x in [-0.5, 0]: a sphere at x = -1 is 0.4 m from it (0.9 m
  // from the unmirrored one).
  EXPECT_NEAR(onePair(robot.model, robot.collisions[0], sphereAt(-1, {-1, 0, 0}, 0.1)).distance, 0.4, kFclTol);
  for (const Vec3<double>& scale : {Vec3<double>(0.5, 1, 1), Vec3<double>(-0.5, 1, 1), Vec3<double>(-1, -1, -1)}) {
    const auto tris = readMeshTriangles(path, scale);
    ASSERT_EQ(tris.size(), 4u);
    Vec3<double> centre = Vec3<double>::Zero();
    for (const auto& t : tris) centre += (t[0] + t[1] + t[2]) / 12.0;
    for (const auto& t : tris)
      EXPECT_GT((t[1] - t[0]).cross(t[2] - t[0]).dot((t[0] + t[1] + t[2]) / 3.0 - centre), 0.0)
          << "scale " << scale.transpose() << ": a triangle winds inwards";
  }
  EXPECT_THROW(readMeshTriangles(path, Vec3<double>(0, 1, 1)), std::invalid_argument);
}

TEST(Collision, CullingGivesALowerBound) {
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  const RobotModel& m = robot.model;
  CollisionModel cm(m, robot.collisions, {obstacle("ball", sphereAt(-1, {0.6, 0.2, -1.0}, 0.15))});
  CollisionData exact(m, cm), culled(m, cm);
  std::mt19937 rng(3);
  Placement<double> base;
  base.t = Vec3<double>(0.01, -0.02, 0.03);
  int bounded = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const VecX<double> q = test::randomVector(rng, m.nq(), -2.5, 2.5);
    computeDistances(m, cm, exact, q, base);
    computeDistances(m, cm, culled, q, base, 0.05);
    for (size_t k = 0; k < cm.pairs().size(); ++k) {
      ASSERT_FALSE(exact.pairs[k].bound_only);
      if (culled.pairs[k].bound_only) {
        ++bounded;
        EXPECT_GT(culled.pairs[k].distance, 0.05);
        EXPECT_LE(culled.pairs[k].distance, exact.pairs[k].distance + kFclTol) << cm.pairs()[k].name;
      } else {
        EXPECT_EQ(culled.pairs[k].distance, exact.pairs[k].distance);
      }
    }
  }
  EXPECT_GT(bounded, 0);
}

// DistanceAnchors along a motion (the paper robot's shapes and a ball, the base drifting): a pair
// bounded through its anchor is still bounded from below (never above FCL's distance, computed at
// every sample alongside) and beyond exact_below; a pair computed is FCL's distance; and the
// anchors bound more pairs than the bounding spheres and capsules alone.
TEST(Collision, AnchorsBoundTheDistanceFromBelowAlongAMotion) {
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  const RobotModel& m = robot.model;
  CollisionModel cm(m, robot.collisions, {obstacle("ball", sphereAt(-1, {0.9, -0.05, -1.05}, 0.08))});
  CollisionData exact(m, cm), culled(m, cm), anchored(m, cm);
  DistanceAnchors anchors;
  const VecX<double> q0 = (VecX<double>(6) << 5, -10, 10, 20, -10, -20).finished() * M_PI / 180;
  const VecX<double> q1 = (VecX<double>(6) << -10, -20, 0, 0, 0, -40).finished() * M_PI / 180;
  constexpr double kBelow = 0.1;  // m
  int by_anchor = 0, computed = 0;
  for (int k = 0; k <= 2000; ++k) {
    const double s = k / 2000.0, u = s * s * (3 - 2 * s);
    const VecX<double> q = q0 + u * (q1 - q0) + 0.3 * std::sin(M_PI * s) * VecX<double>::Ones(6);
    Placement<double> base;
    base.t = Vec3<double>(0.02 * s, -0.01 * s, 0.015 * s * s);
    base.R = Eigen::AngleAxisd(0.05 * s, Vec3<double>(0.6, 0, 0.8)).toRotationMatrix();
    computeDistances(m, cm, exact, q, base);
    computeDistances(m, cm, culled, q, base, kBelow);
    computeDistances(m, cm, anchored, q, base, kBelow, nullptr, &anchors);
    for (size_t j = 0; j < cm.pairs().size(); ++j) {
      ASSERT_FALSE(exact.pairs[j].bound_only);
      if (anchored.pairs[j].bound_only) {
        EXPECT_GT(anchored.pairs[j].distance, kBelow) << cm.pairs()[j].name << " at sample " << k;
        EXPECT_LE(anchored.pairs[j].distance, exact.pairs[j].distance + kFclTol) << cm.pairs()[j].name << " at " << k;
        by_anchor += !culled.pairs[j].bound_only;
      } else {
        ++computed;
        EXPECT_EQ(anchored.pairs[j].distance, exact.pairs[j].distance) << cm.pairs()[j].name << " at sample " << k;
      }
    }
  }
  EXPECT_GT(by_anchor, 1000);  // pairs within the spheres' and capsules' reach, left out by their anchors
  EXPECT_GT(computed, 1000);
}

// d(q, base) along each joint, each attitude direction and each position direction by central
// differences, on separated pairs (an overlap's depth is an estimate: collision.hpp). Step 1e-6:
// the distances converge to ~1e-10 m, so a difference quotient is good to ~1e-4 per rad or m.
// Where a sphere or two capsules meet, FCL's closed forms give exact witness points: 1e-4. Between
// boxes and cylinders the witness points are GJK's last simplex, exact in distance but free to
// slide along a nearly parallel feature (an edge along a face: many nearest points, one
// distance), which moves the rate by the slide times the rotation's lever arm: measured up to
// 1.2e-3 m per rad on this robot (rates up to about 1 m per rad); 1e-2 allows it.
TEST(Collision, GradientsMatchCentralDifferences) {
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  const RobotModel& m = robot.model;
  const int n = m.nq();
  BodyShape box;
  box.kind = BodyShape::Kind::Box;
  box.size = Vec3<double>(0.3, 0.5, 0.2);
  box.placement.t = Vec3<double>(0.9, 0.1, -1.1);
  box.placement.R = Eigen::AngleAxisd(0.4, Vec3<double>(1, 2, 3).normalized()).toRotationMatrix();
  CollisionModel cm(m, robot.collisions, {obstacle("box", box), obstacle("ball", sphereAt(-1, {0.5, -0.4, -0.9}, 0.1))});
  CollisionData data(m, cm), probe(m, cm);
  std::mt19937 rng(11);
  const double h = 1e-6;
  const auto closedForm = [&](const CollisionPair& p) {
    const auto kind = [&](int shape, bool obstacle) {
      return obstacle ? cm.obstacles()[shape].shape.kind : cm.shapes()[shape].kind;
    };
    const auto ka = kind(p.shape_a, false), kb = kind(p.shape_b, p.obstacle);
    using K = BodyShape::Kind;
    return ka == K::Sphere || kb == K::Sphere || (ka == K::Capsule && kb == K::Capsule);
  };
  int checked = 0;
  double worst_closed = 0, worst_gjk = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const VecX<double> q = test::randomVector(rng, n, -2.0, 2.0);
    Placement<double> base;
    base.R = Eigen::AngleAxisd(0.2 * trial, Vec3<double>(0.3, -1, 0.5).normalized()).toRotationMatrix();
    base.t = Vec3<double>(0.05, -0.1, 0.02 * trial);
    computeDistances(m, cm, data, q, base);
    for (size_t k = 0; k < cm.pairs().size(); ++k) {
      if (data.pairs[k].distance < 1e-3) continue;  // overlapping or touching
      const DistanceGradient g = distanceGradient(m, cm, data, static_cast<int>(k), base);
      const auto at = [&](const VecX<double>& qq, const Placement<double>& bb) {
        computeDistances(m, cm, probe, qq, bb);
        return probe.pairs[k].distance;
      };
      double worst = 0;
      for (int j = 0; j < n; ++j) {
        VecX<double> qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        worst = std::max(worst, std::abs(g.dq[j] - (at(qp, base) - at(qm, base)) / (2 * h)));
      }
      for (int a = 0; a < 3; ++a) {
        Placement<double> bp = base, bm = base;
        bp.R = base.R * Eigen::AngleAxisd(h, Vec3<double>::Unit(a)).toRotationMatrix();
        bm.R = base.R * Eigen::AngleAxisd(-h, Vec3<double>::Unit(a)).toRotationMatrix();
        worst = std::max(worst, std::abs(g.dtheta[a] - (at(q, bp) - at(q, bm)) / (2 * h)));
        bp = base;
        bm = base;
        bp.t[a] += h;
        bm.t[a] -= h;
        worst = std::max(worst, std::abs(g.dposition[a] - (at(q, bp) - at(q, bm)) / (2 * h)));
      }
      const bool closed = closedForm(cm.pairs()[k]);
      EXPECT_LT(worst, closed ? 1e-4 : 1e-2) << cm.pairs()[k].name;
      (closed ? worst_closed : worst_gjk) = std::max(closed ? worst_closed : worst_gjk, worst);
      ++checked;
    }
  }
  std::printf("gradient vs central differences: %d pairs, worst %.2e (closed forms), %.2e (GJK)\n", checked,
              worst_closed, worst_gjk);
  EXPECT_GT(checked, 100);
}

// An overlap's gradient points out of it: moving along +dd/dq by a small step raises the distance.
TEST(Collision, OverlapGradientPointsOut) {
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  const RobotModel& m = robot.model;
  CollisionModel cm(m, robot.collisions);
  CollisionData data(m, cm), probe(m, cm);
  std::mt19937 rng(5);
  int overlaps = 0, improved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const VecX<double> q = test::randomVector(rng, m.nq(), -2.5, 2.5);
    computeDistances(m, cm, data, q, Placement<double>::Identity());
    for (size_t k = 0; k < cm.pairs().size(); ++k) {
      if (!(data.pairs[k].distance < -1e-3)) continue;
      const DistanceGradient g = distanceGradient(m, cm, data, static_cast<int>(k), Placement<double>::Identity());
      if (g.dq.norm() == 0) continue;
      ++overlaps;
      computeDistances(m, cm, probe, VecX<double>(q + 1e-3 * g.dq.transpose() / g.dq.norm()), Placement<double>::Identity());
      if (probe.pairs[k].distance > data.pairs[k].distance) ++improved;
    }
  }
  std::printf("overlap gradients: %d of %d raise the distance\n", improved, overlaps);
  EXPECT_GT(overlaps, 10);
  EXPECT_GE(improved, 0.9 * overlaps);
}

TEST(UrdfLoader, CollisionShapesAndStandIns) {
  const LoadedRobot robot = loadRobotUrdfFile(test::paperRobotPath());
  // The example repeats every <visual> as a <collision>: the same shapes, placements and bodies.
  ASSERT_EQ(robot.collisions.size(), robot.visuals.size());
  for (size_t i = 0; i < robot.collisions.size(); ++i) {
    const BodyShape &c = robot.collisions[i], &v = robot.visuals[i];
    EXPECT_EQ(c.body, v.body);
    EXPECT_EQ(c.kind, v.kind);
    EXPECT_EQ((c.placement.t - v.placement.t).norm(), 0.0);
    EXPECT_EQ((c.placement.R - v.placement.R).norm(), 0.0);
    EXPECT_FALSE(c.stand_in);
  }
  // Without <collision>, every link gets the drawing's capsule; the base no solid.
  const LoadedRobot bare = loadRobotUrdfString(kThreeBodyUrdf, "three");
  ASSERT_EQ(bare.collisions.size(), 2u);
  for (const auto& c : bare.collisions) {
    EXPECT_TRUE(c.stand_in);
    EXPECT_GE(c.body, 1);
  }
  EXPECT_EQ(bare.collisions[0].kind, BodyShape::Kind::Capsule);  // l1: from joint 1 to joint 2
  EXPECT_EQ(bare.collisions[1].kind, BodyShape::Kind::Sphere);   // l2: its end effector is its joint
  // A bad collision size is refused, naming the link.
  const std::string bad = std::string(kThreeBodyUrdf).replace(
      std::string(kThreeBodyUrdf).find("</link>"), 7,
      R"(<collision><geometry><sphere radius="-1"/></geometry></collision></link>)");
  try {
    loadRobotUrdfString(bad, "bad.urdf");
    FAIL() << "a negative radius was accepted";
  } catch (const RobotLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'b': collision: geometry: sphere radius"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aerom
