// Tests of aerom::kinematics: URDF loading and validation, Jacobians, momentum matrices, base twist.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "aerom/kinematics.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

using test::paperRobot;
using test::randomVector;

// Central differences with h = 1e-6 on O(1) quantities: truncation ~h^2 = 1e-12, rounding
// ~eps/h = 2e-10; 1e-8 leaves a margin over both.
constexpr double kFdTol = 1e-8;
constexpr double kFdStep = 1e-6;

using Jet1 = ceres::Jet<double, 1>;

// Per-body velocities by exact differentiation of forward kinematics along q(t) = q + t qd
// (automatic differentiation in t), plus the rigid motion of the base twist. This uses neither
// H_b, H_bm nor the Jacobian formulas, so it checks them independently.
struct BodyVelocities {
  std::vector<Vec3<double>> v, w;  // CoM velocity, angular velocity of bodies 0..n, in B
  Vec3<double> com_velocity;       // velocity of the system CoM
};

BodyVelocities bodyVelocities(const RobotModel& model, const VecX<double>& q, const VecX<double>& qd,
                              const BaseTwist<double>& base) {
  const RobotModelTpl<Jet1> mj = model.cast<Jet1>();
  KinematicsDataTpl<Jet1> dj(mj);
  VecX<Jet1> qj(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    qj[i] = Jet1(q[i]);
    qj[i].v[0] = qd[i];
  }
  forwardKinematics(mj, dj, qj);
  BodyVelocities out;
  double M = 0;
  Vec3<double> p_sum = Vec3<double>::Zero();
  for (int i = 0; i <= model.nq(); ++i) {
    Vec3<double> rho, vrel;
    Mat3<double> R, Rdot;
    for (int r = 0; r < 3; ++r) {
      rho[r] = dj.com(r, i).a;
      vrel[r] = dj.com(r, i).v[0];
      for (int c = 0; c < 3; ++c) {
        R(r, c) = dj.link[i].R(r, c).a;
        Rdot(r, c) = dj.link[i].R(r, c).v[0];
      }
    }
    const Mat3<double> W = Rdot * R.transpose();  // [w_rel]x
    const Vec3<double> wrel(W(2, 1), W(0, 2), W(1, 0));
    out.v.push_back(base.linear + base.angular.cross(rho) + vrel);
    out.w.push_back(base.angular + wrel);
    const double m = i == 0 ? model.base.mass : model.links[i - 1].mass;
    M += m;
    p_sum += m * out.v.back();
  }
  out.com_velocity = p_sum / M;
  return out;
}

// Total linear and angular momentum about the base CoM, from per-body velocities.
std::pair<Vec3<double>, Vec3<double>> bruteForceMomentum(const RobotModel& model, const KinematicsData& data,
                                                         const BodyVelocities& bv) {
  Vec3<double> P = Vec3<double>::Zero(), L = Vec3<double>::Zero();
  for (int i = 0; i <= model.nq(); ++i) {
    const double m = i == 0 ? model.base.mass : model.links[i - 1].mass;
    P += m * bv.v[i];
    L += data.inertia[i] * bv.w[i] + m * Vec3<double>(data.com.col(i)).cross(bv.v[i]);
  }
  return {P, L};
}

TEST(UrdfLoader, PaperRobotLoadsWithTriangleInequalityWarnings) {
  const LoadedRobot r = loadRobotUrdfFile(test::paperRobotPath());
  EXPECT_EQ(r.model.nq(), 6);
  EXPECT_DOUBLE_EQ(r.model.totalMass(), 80 + 1.5 + 1.1 + 1.5 + 1.0 + 1.5 + 4.0);
  EXPECT_EQ(r.model.end_effector_frame, "tool0");
  ASSERT_EQ(r.warnings.size(), 3u);  // links 2, 4, 5 of Table 2
  EXPECT_NE(r.warnings[0].find("link2"), std::string::npos);
  EXPECT_NE(r.warnings[1].find("link4"), std::string::npos);
  EXPECT_NE(r.warnings[2].find("link5"), std::string::npos);
  RobotLoadOptions strict;
  strict.strict = true;
  EXPECT_THROW(loadRobotUrdfFile(test::paperRobotPath(), strict), RobotLoadError);
}

TEST(UrdfLoader, PaperRobotTableTwoInertiaPreserved) {
  // Table 2 values, link 6 (its inertial frame is not rotated): exact entries.
  const RobotModel m = paperRobot();
  const Mat3<double>& I = m.links[5].inertia;
  EXPECT_DOUBLE_EQ(I(0, 0), 2.0e-2);
  EXPECT_DOUBLE_EQ(I(0, 1), 2.0e-3);
  EXPECT_DOUBLE_EQ(I(1, 2), 3.2e-3);
  EXPECT_DOUBLE_EQ(I(2, 2), 1.0e-2);
  EXPECT_DOUBLE_EQ(m.base.inertia(0, 2), 0.4);
  // Link 2's CoM at mid-length of its 0.38 m.
  EXPECT_DOUBLE_EQ(m.links[1].com.x(), 0.19);
}

TEST(UrdfLoader, TipFrameAtZeroConfiguration) {
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  forwardKinematics(m, d, VecX<double>::Zero(6));
  // Staircase of docs/robot.md: x = 0.38 + 0.25 + 0.25, z = -(0.30 + 0.20 + 0.32 + 0.40).
  EXPECT_NEAR(d.end_effector.t.x(), 0.88, 1e-15);
  EXPECT_NEAR(d.end_effector.t.y(), 0.0, 1e-15);
  EXPECT_NEAR(d.end_effector.t.z(), -1.22, 1e-15);
}

std::string twoLinkUrdf(const std::string& base_inertial_origin, const std::string& joint1_origin,
                        const std::string& extra = "") {
  return R"(<robot name="t">
  <link name="base"><inertial><origin )" +
         base_inertial_origin + R"(/><mass value="10"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="2.5"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin )" +
         joint1_origin + R"(/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.1 0 0.2" rpy="0.3 0.2 0.1"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.025"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.4" rpy="0 0.5 0"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0 0.1 0.1"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.015"/></inertial></link>)" +
         extra + "</robot>";
}

TEST(UrdfLoader, BaseInertialOffsetIsAbsorbedIntoTheBaseFrame) {
  // Same physical robot written twice: base CoM offset by (0.1, -0.2, 0.3) from the base link
  // frame and the joint placed accordingly, versus CoM at the link origin.
  const RobotModel a =
      loadRobotUrdfString(twoLinkUrdf(R"(xyz="0.1 -0.2 0.3")", R"(xyz="0.1 -0.2 -0.2")"), "a.urdf").model;
  const RobotModel b = loadRobotUrdfString(twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")"), "b.urdf").model;
  KinematicsData da(a), db(b);
  std::mt19937 rng(3);
  for (int k = 0; k < 5; ++k) {
    const VecX<double> q = randomVector(rng, 2, -1, 1), qd = randomVector(rng, 2, -1, 1);
    const auto ta = baseTwist(a, da, q, qd), tb = baseTwist(b, db, q, qd);
    EXPECT_LT((ta.angular - tb.angular).norm(), 1e-15);
    EXPECT_LT((ta.linear - tb.linear).norm(), 1e-15);
  }
}

TEST(UrdfLoader, FixedJointsAreMerged) {
  // l2 split into l2 + a fixed child carrying extra mass: equals l2 with the merged inertia.
  const std::string extra = R"(
  <joint name="f" type="fixed"><parent link="l2"/><child link="lump"/><origin xyz="0 0 0.3"/></joint>
  <link name="lump"><inertial><origin xyz="0 0 0"/><mass value="0.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>)";
  const LoadedRobot r = loadRobotUrdfString(twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")", extra), "m.urdf");
  EXPECT_EQ(r.model.nq(), 2);
  EXPECT_DOUBLE_EQ(r.model.links[1].mass, 0.7);
  // Merged CoM: (0.5*(0,0.1,0.1) + 0.2*(0,0,0.3)) / 0.7.
  EXPECT_NEAR(r.model.links[1].com.y(), 0.05 / 0.7, 1e-15);
  EXPECT_NEAR(r.model.links[1].com.z(), 0.11 / 0.7, 1e-15);
  // Default end effector: the leaf of the fixed chain on the last link.
  EXPECT_EQ(r.model.end_effector_frame, "lump");
  EXPECT_NEAR(r.model.link_to_end_effector.t.z(), 0.3, 1e-15);
}

TEST(UrdfLoader, VisualsAreAttachedToTheirBodiesInTheBodyFrames) {
  // The base CoM sits 0.1, -0.2, 0.3 off the base link's origin: frame B moves there, and so does
  // a visual given in the link frame. A visual on a fixed child of l2 lands on body 2, composed
  // over the fixed joint. l1 has none: a capsule stand-in from its joint to the next.
  const std::string extra = R"(
  <material name="red"><color rgba="1 0 0 0.5"/></material>
  <joint name="f" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0 0 0.3" rpy="0 0 0.5"/></joint>
  <link name="tip"><visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.02" length="0.2"/></geometry>
    <material name="red"/></visual></link>)";
  std::string xml = twoLinkUrdf(R"(xyz="0.1 -0.2 0.3")", R"(xyz="0.1 -0.2 -0.2")", extra);
  xml.replace(xml.find("</inertial></link>"), 18,
              R"(</inertial><visual><geometry><box size="0.4 0.3 0.2"/></geometry></visual></link>)");
  const LoadedRobot r = loadRobotUrdfString(xml, "v.urdf");
  ASSERT_EQ(r.visuals.size(), 3u);
  const BodyShape& box = r.visuals[0];
  EXPECT_EQ(box.kind, BodyShape::Kind::Box);
  EXPECT_EQ(box.body, 0);
  EXPECT_FALSE(box.stand_in);
  EXPECT_LT((box.placement.t - Vec3<double>(-0.1, 0.2, -0.3)).norm(), 1e-15);
  EXPECT_LT((box.size - Vec3<double>(0.4, 0.3, 0.2)).norm(), 1e-15);
  const BodyShape& tip = r.visuals[1];
  EXPECT_EQ(tip.kind, BodyShape::Kind::Cylinder);
  EXPECT_EQ(tip.body, 2);
  EXPECT_EQ(tip.link, "tip");
  EXPECT_LT((tip.placement.t - Vec3<double>(0, 0, 0.4)).norm(), 1e-15);
  EXPECT_LT((tip.placement.R - Eigen::AngleAxisd(0.5, Vec3<double>::UnitZ()).toRotationMatrix()).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(tip.radius, 0.02);
  EXPECT_DOUBLE_EQ(tip.length, 0.2);
  EXPECT_LT((tip.rgba - Eigen::Vector4d(1, 0, 0, 0.5)).norm(), 1e-7);  // urdfdom keeps colours as float
  const BodyShape& stand_in = r.visuals[2];
  EXPECT_TRUE(stand_in.stand_in);
  EXPECT_EQ(stand_in.body, 1);
  EXPECT_EQ(stand_in.kind, BodyShape::Kind::Capsule);
  // From joint 1 (the origin of link frame 1) to joint 2 (0, 0, 0.4): centred, along z.
  EXPECT_LT((stand_in.placement.t - Vec3<double>(0, 0, 0.2)).norm(), 1e-15);
  EXPECT_LT((stand_in.placement.R.col(2) - Vec3<double>::UnitZ()).norm(), 1e-15);
  EXPECT_NEAR(stand_in.length, 0.4, 1e-15);
  EXPECT_NEAR(stand_in.radius, 0.025 * reachBound(r.model), 1e-15);
}

TEST(UrdfLoader, BaseStandInIsTheBoxOfTheBaseInertia) {
  // A rotated, non-diagonal base inertia: the stand-in box of mass m and edges a, b, c has
  // principal moments m (b^2 + c^2) / 12, ... about its axes; so its tensor is the base's.
  std::string xml = twoLinkUrdf(R"(xyz="0 0 0" rpy="0.3 -0.2 0.7")", R"(xyz="0 0 -0.5")");
  const LoadedRobot r = loadRobotUrdfString(xml, "b.urdf");
  const BodyShape* box = nullptr;
  for (const auto& s : r.visuals)
    if (s.body == 0) box = &s;
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->stand_in);
  EXPECT_EQ(box->kind, BodyShape::Kind::Box);
  const double m = r.model.base.mass;
  const Vec3<double> e = box->size;
  const Vec3<double> moments(m * (e.y() * e.y() + e.z() * e.z()) / 12, m * (e.x() * e.x() + e.z() * e.z()) / 12,
                             m * (e.x() * e.x() + e.y() * e.y()) / 12);
  const Mat3<double> I = box->placement.R * moments.asDiagonal() * box->placement.R.transpose();
  EXPECT_LT((I - r.model.base.inertia).norm(), 1e-13 * r.model.base.inertia.norm());
  EXPECT_NEAR(box->placement.R.determinant(), 1.0, 1e-14);
  EXPECT_LT(box->rgba[3], 0.5) << "the inertia box is drawn translucent: the arm moves inside it";
}

TEST(UrdfLoader, ABodyWithoutVisualsIsDrawnAsItsCollisionShapes) {
  // hex3 has <collision> shapes and no <visual>: it is drawn as what the distance checks see, each
  // shape where its collision twin is, in the stand-ins' colours. A link with neither gets the
  // capsule stand-in (no link name).
  std::ifstream in(test::sourcePath("tests/data/hex3.urdf"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const LoadedRobot r = loadRobotUrdfString(text, "hex3.urdf");
  ASSERT_EQ(r.visuals.size(), r.collisions.size());
  for (size_t k = 0; k < r.visuals.size(); ++k) {
    const BodyShape &v = r.visuals[k], &c = r.collisions[k];
    EXPECT_TRUE(v.stand_in);
    EXPECT_EQ(v.link, c.link);
    EXPECT_EQ(v.body, c.body);
    EXPECT_EQ(v.kind, c.kind);
    EXPECT_EQ(v.placement.t, c.placement.t);
    EXPECT_EQ(v.placement.R, c.placement.R);
    EXPECT_EQ(v.size, c.size);
    EXPECT_EQ(v.radius, c.radius);
    EXPECT_EQ(v.rgba[3], 1.0);
  }
  const std::string l3 = R"(<collision><origin xyz="0.08 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>)";
  text.erase(text.find(l3), l3.size());
  const LoadedRobot bare = loadRobotUrdfString(text, "hex3.urdf");
  const BodyShape& last = bare.visuals.back();
  EXPECT_EQ(last.body, 3);
  EXPECT_EQ(last.kind, BodyShape::Kind::Capsule);
  EXPECT_TRUE(last.link.empty());
  // The example robot has its own visuals: none is a stand-in.
  for (const BodyShape& v : loadRobotUrdfFile(test::paperRobotPath()).visuals) EXPECT_FALSE(v.stand_in);
}

TEST(UrdfLoader, BadVisualsAreRefused) {
  const auto with_visual = [](const std::string& visual) {
    std::string xml = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
    xml.replace(xml.find("</inertial></link>"), 18, "</inertial>" + visual + "</link>");
    return xml;
  };
  const auto expectRefused = [&](const std::string& visual, const std::string& fragment) {
    try {
      loadRobotUrdfString(with_visual(visual), "bad.urdf");
      ADD_FAILURE() << "accepted: " << visual;
    } catch (const RobotLoadError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.urdf: link 'base': visual"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectRefused(R"(<visual><geometry><box size="0 1 1"/></geometry></visual>)", "box size must be finite and > 0");
  expectRefused(R"(<visual><geometry><cylinder radius="-1" length="1"/></geometry></visual>)", "cylinder radius");
  expectRefused(R"(<visual><geometry><sphere radius="0"/></geometry></visual>)", "sphere radius");
  expectRefused(R"(<visual><geometry><mesh filename="http://example.org/body.stl"/></geometry></visual>)",
                "only file paths");
  // package:// through ROS_PACKAGE_PATH: found in an entry that holds the package or is it.
  const std::string package_mesh = R"(<visual><geometry><mesh filename="package://uav_description/meshes/body.stl"/></geometry></visual>)";
  const char* saved = std::getenv("ROS_PACKAGE_PATH");
  const std::string saved_value = saved ? saved : "";
  unsetenv("ROS_PACKAGE_PATH");
  // A package found nowhere does not stop the robot loading (planning needs no mesh): a warning names
  // the variable, the mesh stays its URI for what reads it to refuse, and --strict refuses it here.
  const auto expectWarned = [&](const std::string& visual, const std::string& fragment) {
    const LoadedRobot r = loadRobotUrdfString(with_visual(visual), "uav.urdf");
    ASSERT_EQ(r.warnings.size(), 1u);
    EXPECT_NE(r.warnings[0].find("uav.urdf: link 'base': visual: mesh filename 'package://uav_description/meshes/body.stl'"),
              std::string::npos) << r.warnings[0];
    EXPECT_NE(r.warnings[0].find(fragment), std::string::npos) << r.warnings[0];
    EXPECT_EQ(r.visuals[0].mesh, "package://uav_description/meshes/body.stl");
    RobotLoadOptions strict;
    strict.strict = true;
    try {
      loadRobotUrdfString(with_visual(visual), "uav.urdf", strict);
      ADD_FAILURE() << "accepted with strict: " << visual;
    } catch (const RobotLoadError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectWarned(package_mesh, "package 'uav_description' is in no folder of ROS_PACKAGE_PATH (unset)");
  const std::filesystem::path ws = std::filesystem::temp_directory_path() / ("aerom_pkg_" + std::to_string(::getpid()));
  std::filesystem::create_directories(ws / "src" / "uav_description" / "meshes");
  setenv("ROS_PACKAGE_PATH", ("/nonexistent:" + (ws / "src").string()).c_str(), 1);
  EXPECT_EQ(loadRobotUrdfString(with_visual(package_mesh), "uav.urdf").visuals[0].mesh,
            (ws / "src" / "uav_description" / "meshes" / "body.stl").string());
  setenv("ROS_PACKAGE_PATH", (ws / "src" / "uav_description").string().c_str(), 1);
  EXPECT_EQ(loadRobotUrdfString(with_visual(package_mesh), "uav.urdf").visuals[0].mesh,
            (ws / "src" / "uav_description" / "meshes" / "body.stl").string());
  setenv("ROS_PACKAGE_PATH", (ws / "elsewhere").string().c_str(), 1);
  expectWarned(package_mesh, "package 'uav_description' is in no folder of ROS_PACKAGE_PATH ('");
  expectRefused(R"(<visual><geometry><mesh filename="package://uav_description"/></geometry></visual>)",
                "expected package://PACKAGE/PATH");
  std::filesystem::remove_all(ws);
  if (saved) setenv("ROS_PACKAGE_PATH", saved_value.c_str(), 1); else unsetenv("ROS_PACKAGE_PATH");
  expectRefused(R"(<visual><origin xyz="0 0 nan"/><geometry><sphere radius="1"/></geometry></visual>)",
                "origin: xyz '0 0 nan': 'nan' is not a finite number");
  expectRefused(R"(<visual><geometry><sphere radius="1"/></geometry><geometry><sphere radius="2"/></geometry></visual>)",
                "<geometry> given twice");
  expectRefused(R"(<visual><geometry><sphere radius="1"/></geometry><material name="m"><color rgba="2 0 0 1"/></material></visual>)",
                "rgba must be 4 numbers in [0, 1]");
  // A relative mesh path is taken from the URDF's folder.
  const LoadedRobot r = loadRobotUrdfString(
      with_visual(R"(<visual><geometry><mesh filename="meshes/body.stl" scale="2 2 2"/></geometry></visual>)"),
      "/robots/uav.urdf");
  EXPECT_EQ(r.visuals[0].mesh, "/robots/meshes/body.stl");
  EXPECT_LT((r.visuals[0].size - Vec3<double>(2, 2, 2)).norm(), 1e-15);
}

void expectLoadError(const std::string& xml, const std::string& fragment) {
  try {
    loadRobotUrdfString(xml, "bad.urdf");
    ADD_FAILURE() << "expected RobotLoadError mentioning '" << fragment << "'";
  } catch (const RobotLoadError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.urdf"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(UrdfLoader, BadInputsGiveClearErrors) {
  EXPECT_THROW(loadRobotUrdfFile("/nonexistent/robot.urdf"), RobotLoadError);
  expectLoadError("<robot name='x'><link name='a'>", "not a valid URDF");
  expectLoadError(R"(<robot name="x"><link name="b"><inertial><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>)",
                  "no revolute joint");
  std::string zero_mass = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  zero_mass.replace(zero_mass.find(R"(<mass value="0.5"/>)"), 19, R"(<mass value="0"/>  )");
  expectLoadError(zero_mass, "mass");
  std::string negative = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  negative.replace(negative.find(R"(<mass value="1"/>)"), 17, R"(<mass value="-1"/>)");
  expectLoadError(negative, "link 'l1': mass");
  std::string nan = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  nan.replace(nan.find(R"(ixx="0.01" ixy="0.001")"), 10, R"(ixx="nan" )");
  expectLoadError(nan, "l1");
  std::string no_ixy = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  no_ixy.replace(no_ixy.find(R"( ixy="0.001")"), 12, "");
  expectLoadError(no_ixy, "link 'l1': inertial: inertia: ixy missing");  // urdfdom needs all six too
  std::string xacro = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="${len} 0 -0.5")");
  expectLoadError(xacro, "origin: xyz '${len} 0 -0.5': '${len}' is not a finite number (an unexpanded xacro "
                         "expression: run xacro on the file first)");
  std::string xacro_mass = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  xacro_mass.replace(xacro_mass.find(R"(<mass value="1"/>)"), 17, R"x(<mass value="$(arg m)"/>)x");
  expectLoadError(xacro_mass, "mass: value '$(arg m)' is not a finite number (an unexpanded xacro expression");
  std::string notpd = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  notpd.replace(notpd.find(R"(ixx="0.01" ixy="0.001")"), 10, R"(ixx="-0.1")");
  expectLoadError(notpd, "not positive definite");
  const std::string branch = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")", R"(
  <joint name="j3" type="revolute"><parent link="l1"/><child link="l3"/><origin xyz="0 0 0.4"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l3"><inertial><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.015"/></inertial></link>)");
  expectLoadError(branch, "branching");
  std::string prismatic = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  prismatic.replace(prismatic.find(R"(name="j2" type="revolute")"), 25, R"(name="j2" type="prismatic")");
  expectLoadError(prismatic, "type");
  std::string limits = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  limits.replace(limits.find(R"(lower="-3" upper="3")"), 20, R"(lower="3" upper="-3")");
  expectLoadError(limits, "limit");
  std::string no_range = twoLinkUrdf(R"(xyz="0 0 0")", R"(xyz="0 0 -0.5")");
  no_range.replace(no_range.find(R"(lower="-3" upper="3")"), 20, "");  // urdfdom: both 0
  expectLoadError(no_range, "limit: lower (0) must be below upper (0): a joint that cannot move is a fixed one");
}

TEST(Kinematics, CoordinateAxisJointsMatchTheGeneralRotation) {
  // forwardKinematics multiplies by a coordinate axis' rotation through its zero pattern and by any
  // other axis densely. Tilting each axis by 1e-200 (still unit in double) takes the dense path for
  // the same joint: the two agree to rounding, and the coordinate path is taken only for +-e_k.
  const RobotModel m = paperRobot();
  RobotModel tilted = m;
  for (auto& joint : tilted.joints) {
    ASSERT_GE(detail::coordinateAxisIndex(joint.axis), 0);
    joint.axis[(detail::coordinateAxisIndex(joint.axis) + 1) % 3] = 1e-200;
    ASSERT_EQ(detail::coordinateAxisIndex(joint.axis), -1);
  }
  EXPECT_EQ(detail::coordinateAxisIndex(Vec3<double>(0, 0, -1)), 2);
  EXPECT_EQ(detail::coordinateAxisIndex(Vec3<double>(0, 0.6, 0.8)), -1);
  KinematicsData d(m), dt(tilted);
  const double eps = std::numeric_limits<double>::epsilon();  // entries of R and of the inertias <= 1
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const VecX<double> q = randomVector(rng, 6, -3, 3), qd = randomVector(rng, 6, -1, 1);
    const BaseTwist<double> a = baseTwist(m, d, q, qd), b = baseTwist(tilted, dt, q, qd);
    for (int i = 0; i <= 6; ++i) {
      EXPECT_LT((d.link[i].R - dt.link[i].R).cwiseAbs().maxCoeff(), 8 * eps) << "link " << i;
      EXPECT_LT((d.link[i].t - dt.link[i].t).cwiseAbs().maxCoeff(), 8 * eps) << "link " << i;
      EXPECT_LT((d.inertia[i] - dt.inertia[i]).cwiseAbs().maxCoeff(), 8 * eps) << "link " << i;
    }
    EXPECT_LT((d.axis - dt.axis).cwiseAbs().maxCoeff(), 8 * eps);
    EXPECT_LT((a.angular - b.angular).norm(), 1e-14 * (1 + a.angular.norm()));
    EXPECT_LT((a.linear - b.linear).norm(), 1e-14 * (1 + a.linear.norm()));
  }
}

TEST(Kinematics, BodyPlacementsAreForwardKinematicsWithoutTheInertias) {
  // The base position (CoM invariant) and the end-effector pose use bodyPlacements: the same
  // placements, axes, origins and CoMs as forwardKinematics, bit for bit, and the inertias untouched.
  const RobotModel m = paperRobot();
  KinematicsData full(m), part(m);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const VecX<double> q = randomVector(rng, 6, -3, 3);
    forwardKinematics(m, full, q);
    for (auto& I : part.inertia) I.setConstant(-7.0);  // a value forwardKinematics never writes
    bodyPlacements(m, part, q);
    for (int i = 0; i <= 6; ++i) {
      EXPECT_EQ(part.link[i].R, full.link[i].R) << "link " << i;
      EXPECT_EQ(part.link[i].t, full.link[i].t) << "link " << i;
      EXPECT_TRUE((part.inertia[i].array() == -7.0).all()) << "inertia " << i << " was written";
    }
    EXPECT_EQ(part.axis, full.axis);
    EXPECT_EQ(part.joint_origin, full.joint_origin);
    EXPECT_EQ(part.com, full.com);
    EXPECT_EQ(part.system_com, full.system_com);
    EXPECT_EQ(part.total_mass, full.total_mass);
    EXPECT_EQ(part.end_effector.R, full.end_effector.R);
    EXPECT_EQ(part.end_effector.t, full.end_effector.t);
  }
  EXPECT_THROW(bodyPlacements(m, part, VecX<double>::Zero(5)), std::invalid_argument);
}

TEST(Kinematics, BodyJacobiansMatchFiniteDifferences) {
  const RobotModel m = paperRobot();
  KinematicsData d(m), dp(m), dm(m);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 5; ++trial) {
    const VecX<double> q = randomVector(rng, 6, -2, 2);
    forwardKinematics(m, d, q);
    for (int body = 0; body <= 6; ++body) {
      Mat3X<double> JT(3, 6), JR(3, 6);
      bodyJacobians(d, body, JT, JR);
      for (int k = 0; k < 6; ++k) {
        VecX<double> qp = q, qm = q;
        qp[k] += kFdStep;
        qm[k] -= kFdStep;
        forwardKinematics(m, dp, qp);
        forwardKinematics(m, dm, qm);
        const Vec3<double> fd_v = (dp.com.col(body) - dm.com.col(body)) / (2 * kFdStep);
        const Vec3<double> fd_w = logSO3<double>(dm.link[body].R.transpose() * dp.link[body].R);
        // fd_w is the rotation in body axes over 2h; bring it to B.
        const Vec3<double> fd_w_B = d.link[body].R * fd_w / (2 * kFdStep);
        EXPECT_LT((JT.col(k) - fd_v).norm(), kFdTol) << "body " << body << " joint " << k;
        EXPECT_LT((JR.col(k) - fd_w_B).norm(), kFdTol) << "body " << body << " joint " << k;
      }
    }
  }
}

// J_m of the end effector at q against central differences of its placement; returns J_m.
Mat6X<double> expectEndEffectorJacobianMatchesFiniteDifferences(const RobotModel& m, const VecX<double>& q) {
  KinematicsData d(m), dp(m), dm(m);
  forwardKinematics(m, d, q);
  computeEndEffectorJacobians(m, d);
  for (int k = 0; k < m.nq(); ++k) {
    VecX<double> qp = q, qm = q;
    qp[k] += kFdStep;
    qm[k] -= kFdStep;
    forwardKinematics(m, dp, qp);
    forwardKinematics(m, dm, qm);
    const Vec3<double> fd_v = (dp.end_effector.t - dm.end_effector.t) / (2 * kFdStep);
    const Vec3<double> fd_w =
        d.end_effector.R * logSO3<double>(dm.end_effector.R.transpose() * dp.end_effector.R) / (2 * kFdStep);
    EXPECT_LT((d.Jm.block<3, 1>(0, k) - fd_v).norm(), kFdTol) << "joint " << k + 1;
    EXPECT_LT((d.Jm.block<3, 1>(3, k) - fd_w).norm(), kFdTol) << "joint " << k + 1;
  }
  return d.Jm;
}

TEST(Kinematics, EndEffectorJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(2);
  (void)expectEndEffectorJacobianMatchesFiniteDifferences(paperRobot(), randomVector(rng, 6, -2, 2));
}

TEST(Kinematics, AnEndEffectorMidArmMovesWithItsBodyOnly) {
  // A camera fixed to link 3 of tests/data/odd6.urdf as the end effector: its placement is body
  // 3's times the fixed offset, its Jacobian against central differences has zero columns for
  // joints 4..6, which move the rest of the arm but not it; payloads go to its body; and a frame
  // on the base, or no frame of that name, is refused by name.
  const std::string odd6 = std::string(AEROM_SOURCE_DIR) + "/tests/data/odd6.urdf";
  RobotLoadOptions camera;
  camera.end_effector = "camera";
  const RobotModel m = loadRobotUrdfFile(odd6, camera).model;
  const RobotModel tool = loadRobotUrdfFile(odd6).model;
  EXPECT_EQ(m.endEffectorBody(), 3);
  EXPECT_EQ(tool.endEffectorBody(), 6);
  KinematicsData d(m);
  std::mt19937 rng(23);
  const VecX<double> q = randomVector(rng, 6, -1.5, 1.5);
  forwardKinematics(m, d, q);
  const Placement<double> expected = d.link[3] * m.link_to_end_effector;
  EXPECT_LT((d.end_effector.t - expected.t).norm(), 1e-15);
  EXPECT_LT((d.end_effector.R - expected.R).norm(), 1e-15);
  const Mat6X<double> Jm = expectEndEffectorJacobianMatchesFiniteDifferences(m, q);
  for (int k = 0; k < 6; ++k) {
    if (k >= 3) EXPECT_EQ(Jm.col(k).norm(), 0.0) << "joint " << k + 1;
    else EXPECT_GT(Jm.col(k).norm(), 1e-3) << "joint " << k + 1;
  }
  const RobotModel loaded = withPayload(m, 0.2);
  EXPECT_NEAR(loaded.links[2].mass, m.links[2].mass + 0.2, 1e-15);
  EXPECT_EQ(loaded.links[5].mass, m.links[5].mass);
  // The last link's stand-in capsule reaches the tool when the end effector is there, else twice
  // the link's CoM (not the camera's offset, a placement in another body).
  const auto lastCapsule = [](const RobotModel& model) { return withStandIns(model, {}, false).back(); };
  EXPECT_EQ(lastCapsule(m).body, 6);
  EXPECT_NEAR(lastCapsule(m).length, 2 * m.links[5].com.norm(), 1e-15);
  EXPECT_NEAR(lastCapsule(tool).length, tool.link_to_end_effector.t.norm(), 1e-15);
  for (const char* bad : {"battery", "nothing"}) {
    RobotLoadOptions o;
    o.end_effector = bad;
    try {
      (void)loadRobotUrdfFile(odd6, o);
      ADD_FAILURE() << bad << " accepted";
    } catch (const RobotLoadError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("end effector '") + bad + "'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string(bad) == "battery"
                                               ? "fixed to the base: no joint moves it"
                                               : "no link or frame of that name (a moving link or a frame fixed "
                                                 "to one: l1, l2, l3, camera, l4, l5, l6, tool0)"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Kinematics, MomentumMatricesMatchBruteForceMomentum) {
  // [P; L] = H_b xi + H_bm qd for arbitrary (not momentum-conserving) base twists xi.
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const VecX<double> q = randomVector(rng, 6, -2, 2), qd = randomVector(rng, 6, -1, 1);
    BaseTwist<double> xi;
    xi.linear = randomVector(rng, 3, -1, 1);
    xi.angular = randomVector(rng, 3, -1, 1);
    forwardKinematics(m, d, q);
    computeMomentumMatrices(m, d);
    Eigen::Matrix<double, 6, 1> x;
    x << xi.linear, xi.angular;
    const Eigen::Matrix<double, 6, 1> h = d.Hb * x + d.Hbm * qd;
    const auto [P, L] = bruteForceMomentum(m, d, bodyVelocities(m, q, qd, xi));
    // Terms up to ~100 kg m/s: rounding ~1e-13.
    EXPECT_LT((h.head<3>() - P).norm(), 1e-12);
    EXPECT_LT((h.tail<3>() - L).norm(), 1e-12);
  }
}

TEST(Kinematics, BaseTwistConservesMomentumAndFixesTheSystemCom) {
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const VecX<double> q = randomVector(rng, 6, -M_PI, M_PI), qd = randomVector(rng, 6, -1, 1);
    const BaseTwist<double> tw = baseTwist(m, d, q, qd);
    const BodyVelocities bv = bodyVelocities(m, q, qd, tw);
    const auto [P, L] = bruteForceMomentum(m, d, bv);
    EXPECT_LT(P.norm(), 1e-12);
    EXPECT_LT(L.norm(), 1e-12);
    EXPECT_LT(bv.com_velocity.norm(), 1e-13);
  }
}

TEST(Kinematics, BaseTwistEqualsMinusHbInverseHbm) {
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  std::mt19937 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const VecX<double> q = randomVector(rng, 6, -2, 2), qd = randomVector(rng, 6, -1, 1);
    const BaseTwist<double> tw = baseTwist(m, d, q, qd);
    computeMomentumMatrices(m, d);
    const Eigen::Matrix<double, 6, 1> xi = -d.Hb.ldlt().solve(d.Hbm * qd);
    EXPECT_LT((xi.head<3>() - tw.linear).norm(), 1e-14);
    EXPECT_LT((xi.tail<3>() - tw.angular).norm(), 1e-14);
    EXPECT_LT((d.Hb - d.Hb.transpose()).norm(), 1e-14 * d.Hb.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat6<double>>(d.Hb).eigenvalues().minCoeff(), 0.0);
  }
}

TEST(UrdfLoader, AMasslessLinkIsAcceptedWithAWarningAndAddsNothing) {
  // tests/data/hex3.urdf with a massless link (no <inertial>) and a fourth joint about x between
  // l2 and l3, at l3's origin: held at 0, that robot is hex3, so its momentum matrices and base
  // twist are hex3's, and its fourth column is the wrist joint's alone.
  std::ifstream in(test::sourcePath("tests/data/hex3.urdf"));
  const std::string hex3((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string with_wrist = hex3;
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = with_wrist.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    with_wrist.replace(at, from.size(), to);
  };
  replace(R"(<link name="tip"/>)", R"(<link name="tip"/><link name="lw"/>)");
  replace(R"(<parent link="l2"/><child link="l3"/>)", R"(<parent link="l2"/><child link="lw"/>)");
  replace(R"(<joint name="jt")", R"(<joint name="jw" type="revolute"><parent link="lw"/><child link="l3"/>
    <axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint><joint name="jt")");
  const LoadedRobot r3 = loadRobotUrdfString(hex3, "hex3.urdf");
  const LoadedRobot r4 = loadRobotUrdfString(with_wrist, "hex4.urdf");
  ASSERT_EQ(r4.model.nq(), 4);
  EXPECT_EQ(r4.model.links[2].mass, 0.0);
  ASSERT_EQ(r4.warnings.size(), r3.warnings.size() + 1);
  EXPECT_NE(r4.warnings.back().find("link 'lw': massless"), std::string::npos) << r4.warnings.back();
  RobotLoadOptions strict;
  strict.strict = true;
  EXPECT_THROW(loadRobotUrdfString(with_wrist, "hex4.urdf", strict), RobotLoadError);
  // Inertia without mass stays refused.
  std::string inertia_only = with_wrist;
  inertia_only.replace(inertia_only.find(R"(<link name="lw"/>)"), 17, R"(<link name="lw"><inertial><mass value="0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>)");
  expectLoadError(inertia_only, "link 'lw': mass");

  KinematicsData d3(r3.model), d4(r4.model);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const VecX<double> q = randomVector(rng, 3, -1, 1), qd = randomVector(rng, 3, -1, 1);
    VecX<double> q4(4), qd4(4);
    q4 << q, 0.0;
    qd4 << qd, 0.0;
    const BaseTwist<double> t3 = baseTwist(r3.model, d3, q, qd), t4 = baseTwist(r4.model, d4, q4, qd4);
    computeMomentumMatrices(r3.model, d3);
    computeMomentumMatrices(r4.model, d4);
    EXPECT_LT((d3.Hb - d4.Hb).norm(), 1e-15 * d3.Hb.norm());
    EXPECT_LT((d3.Hbm - d4.Hbm.leftCols(3)).norm(), 1e-15 * d3.Hbm.norm());
    EXPECT_LT((t3.angular - t4.angular).norm(), 1e-15 * t3.angular.norm() + 1e-18);
    EXPECT_LT((t3.linear - t4.linear).norm(), 1e-15 * t3.linear.norm() + 1e-18);
    EXPECT_GT(d4.Hbm.col(3).norm(), 0.0);  // the wrist joint turns l3
  }
}

TEST(UrdfLoader, AFloatingJointFromABareRootIsTheBasesOwnFreedom) {
  // A simulator's file: a bare "world" link and a floating joint to the UAV body. aerom models the
  // base's six degrees of freedom itself, so the body is the base and the model is the file's
  // without the two, bit for bit (the joint's origin, a starting pose, is dropped).
  std::ifstream in(test::sourcePath("tests/data/hex3.urdf"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string world = R"(<link name="world"/>
    <joint name="world_to_body" type="floating"><parent link="world"/><child link="body"/>
      <origin xyz="1 2 3" rpy="0.1 0.2 0.3"/></joint>)";
  std::string floating = text;
  floating.insert(floating.find("<link name=\"body\">"), world);
  const LoadedRobot a = loadRobotUrdfString(floating, "floating.urdf");
  const LoadedRobot b = loadRobotUrdfString(text, "hex3.urdf");
  ASSERT_EQ(a.model.nq(), 3);
  EXPECT_EQ(a.model.base_link, "body");
  EXPECT_EQ(a.model.base.mass, b.model.base.mass);
  EXPECT_EQ(a.model.base.inertia, b.model.base.inertia);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.model.joints[i].parent_to_joint.t, b.model.joints[i].parent_to_joint.t);
    EXPECT_EQ(a.model.joints[i].parent_to_joint.R, b.model.joints[i].parent_to_joint.R);
    EXPECT_EQ(a.model.joints[i].axis, b.model.joints[i].axis);
    EXPECT_EQ(a.model.links[i].inertia, b.model.links[i].inertia);
  }
  EXPECT_EQ(a.frames, b.frames);
  ASSERT_EQ(a.warnings.size(), b.warnings.size() + 1);
  EXPECT_NE(a.warnings.back().find("joint 'world_to_body': floating, from the bare root link 'world'"), std::string::npos)
      << a.warnings.back();
  const auto refused = [](const std::string& urdf, const RobotLoadOptions& o, const std::string& fragment) {
    try {
      loadRobotUrdfString(urdf, "bad.urdf", o);
      ADD_FAILURE() << "expected an error mentioning '" << fragment << "'";
    } catch (const RobotLoadError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  RobotLoadOptions strict;
  strict.strict = true;
  refused(floating, strict, "joint 'world_to_body': floating, from the bare root link 'world'");
  // Locked, it is a fixed joint: the root is merged into the base, the joint's origin kept.
  RobotLoadOptions lock;
  lock.locked_joints = {"world_to_body"};
  const LoadedRobot locked = loadRobotUrdfString(floating, "floating.urdf", lock);
  EXPECT_EQ(locked.model.base_link, "world");
  EXPECT_EQ(locked.model.base.mass, b.model.base.mass);
  // A root that is not bare (a shape on it), and a floating joint on the chain, are refused.
  std::string shaped = floating;
  shaped.replace(shaped.find(R"(<link name="world"/>)"), 20,
                 R"(<link name="world"><visual><geometry><sphere radius="1"/></geometry></visual></link>)");
  refused(shaped, {}, "joint 'world_to_body': type: floating: the one floating joint aerom takes is the base's own");
  std::string on_chain = text;
  on_chain.replace(on_chain.find(R"(<joint name="j2" type="revolute">)"), 33, R"(<joint name="j2" type="floating">)");
  refused(on_chain, {}, "joint 'j2': type: floating");
}

TEST(UrdfLoader, LockedJointsAreFixedOnesAtZero) {
  // A quadrotor as simulators describe it: four continuous rotor joints on the base, a 2-joint arm
  // and two prismatic fingers (one a mimic). Locked, it is the same file with those joints fixed.
  std::ifstream in(test::sourcePath("tests/data/quad_rotors_gripper.urdf"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<std::string> off_arm = {"rotor_0_joint", "rotor_1_joint", "rotor_2_joint",
                                            "rotor_3_joint", "finger_left_joint", "finger_right_joint"};
  RobotLoadOptions lock;
  lock.locked_joints = off_arm;
  const LoadedRobot locked = loadRobotUrdfString(text, "quad.urdf", lock);
  std::string fixed = text;
  for (const std::string kind : {R"(type="continuous")", R"(type="prismatic")"})
    for (auto at = fixed.find(kind); at != std::string::npos; at = fixed.find(kind)) fixed.replace(at, kind.size(), R"(type="fixed")");
  const std::string mimic = R"(<mimic joint="finger_left_joint"/>)";
  fixed.erase(fixed.find(mimic), mimic.size());
  const LoadedRobot reference = loadRobotUrdfString(fixed, "quad.urdf");
  const RobotModel &a = locked.model, &b = reference.model;
  ASSERT_EQ(a.nq(), 2);
  ASSERT_EQ(b.nq(), 2);
  EXPECT_EQ(a.base.mass, b.base.mass);
  EXPECT_EQ(a.base.inertia, b.base.inertia);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].parent_to_joint.t, b.joints[i].parent_to_joint.t);
    EXPECT_EQ(a.joints[i].parent_to_joint.R, b.joints[i].parent_to_joint.R);
    EXPECT_EQ(a.links[i].mass, b.links[i].mass);
    EXPECT_EQ(a.links[i].com, b.links[i].com);
    EXPECT_EQ(a.links[i].inertia, b.links[i].inertia);
  }
  EXPECT_EQ(a.end_effector_frame, "tool0");
  EXPECT_EQ(a.link_to_end_effector.t, b.link_to_end_effector.t);
  EXPECT_EQ(locked.frames, reference.frames);
  EXPECT_NEAR(a.totalMass(), 1.5 + 4 * 0.02 + 0.1 + 0.08 + 0.05 + 2 * 0.01, 1e-15);
  EXPECT_EQ(locked.collisions.size(), reference.collisions.size());

  // Unlocked, the rotors branch off the base: refused, saying what to do.
  try {
    loadRobotUrdfString(text, "bad.urdf");
    ADD_FAILURE() << "a branching robot was accepted";
  } catch (const RobotLoadError& e) {
    EXPECT_NE(std::string(e.what()).find("branching tree"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lock"), std::string::npos) << e.what();
  }
  const auto refused = [&](std::vector<std::string> names, const std::string& fragment) {
    RobotLoadOptions o;
    o.locked_joints = std::move(names);
    try {
      loadRobotUrdfString(text, "bad.urdf", o);
      ADD_FAILURE() << "expected an error mentioning '" << fragment << "'";
    } catch (const RobotLoadError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  std::vector<std::string> typo = off_arm;
  typo[0] = "rotor0_joint";
  refused(typo, "locked joint 'rotor0_joint': no joint of that name in the robot (its moving joints: arm_1_joint, "
                "arm_2_joint, finger_left_joint, finger_right_joint, rotor_0_joint, rotor_1_joint, rotor_2_joint, "
                "rotor_3_joint)");
  std::vector<std::string> twice = off_arm;
  twice.push_back("rotor_1_joint");
  refused(twice, "locked joint 'rotor_1_joint': named twice");
  std::vector<std::string> fingers_free(off_arm.begin(), off_arm.begin() + 4);
  refused(fingers_free, "joint 'finger_left_joint': type");  // prismatic, on the chain unless locked
  // A mimic joint on the chain is no degree of freedom of its own.
  std::ifstream hex(test::sourcePath("tests/data/hex3.urdf"));
  std::string follows((std::istreambuf_iterator<char>(hex)), std::istreambuf_iterator<char>());
  const std::string j2 = R"(<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>)";
  follows.replace(follows.find(j2), j2.size(), j2 + R"(<mimic joint="j1"/>)");
  expectLoadError(follows, "joint 'j2': mimic");
}

TEST(Kinematics, FixedBaseTwistIsZero) {
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  const BaseTwist<double> tw = baseTwist(m, d, VecX<double>::Ones(6), VecX<double>::Ones(6), BaseMode::Fixed);
  EXPECT_EQ(tw.angular.norm(), 0.0);
  EXPECT_EQ(tw.linear.norm(), 0.0);
}

TEST(Kinematics, GeneralizedJacobianGivesEndEffectorVelocityOfTheFreeSystem) {
  // J_g qd must equal the end-effector twist computed from the base twist and J_b, J_m, and its
  // linear part must match differentiating the inertial end-effector position.
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  std::mt19937 rng(7);
  const VecX<double> q = randomVector(rng, 6, -2, 2), qd = randomVector(rng, 6, -1, 1);
  const BaseTwist<double> tw = baseTwist(m, d, q, qd);
  computeGeneralizedJacobian(m, d);
  Eigen::Matrix<double, 6, 1> xi;
  xi << tw.linear, tw.angular;
  const Eigen::Matrix<double, 6, 1> ve = d.Jb * xi + d.Jm * qd;
  EXPECT_LT((d.Jg * qd - ve).norm(), 1e-13);
  // ... and (all in B at this instant) the EE velocity from the base rigid motion plus the arm.
  const Vec3<double> pe = d.end_effector.t;
  const Vec3<double> v_direct = tw.linear + tw.angular.cross(pe) + d.Jm.topRows<3>() * qd;
  EXPECT_LT((ve.head<3>() - v_direct).norm(), 1e-14);
}

TEST(Kinematics, JetAndDoubleAgreeAndJetDerivativeIsTheTwistMap) {
  // baseTwist is linear in qd: d(twist)/d(qd) computed by Jets equals -H_b^{-1} H_bm.
  using Jet = ceres::Jet<double, 6>;
  const RobotModel m = paperRobot();
  const RobotModelTpl<Jet> mj = m.cast<Jet>();
  KinematicsData d(m);
  KinematicsDataTpl<Jet> dj(mj);
  std::mt19937 rng(8);
  const VecX<double> q = randomVector(rng, 6, -2, 2), qd = randomVector(rng, 6, -1, 1);
  VecX<Jet> qj(6), qdj(6);
  for (int i = 0; i < 6; ++i) {
    qj[i] = Jet(q[i]);
    qdj[i] = Jet(qd[i], i);
  }
  const BaseTwist<double> tw = baseTwist(m, d, q, qd);
  const BaseTwist<Jet> twj = baseTwist(mj, dj, qj, qdj);
  computeMomentumMatrices(m, d);
  const Mat6X<double> map = -d.Hb.ldlt().solve(d.Hbm);
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(twj.linear[r].a, tw.linear[r], 1e-15);
    EXPECT_NEAR(twj.angular[r].a, tw.angular[r], 1e-15);
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(twj.linear[r].v[k], map(r, k), 1e-14);
      EXPECT_NEAR(twj.angular[r].v[k], map(3 + r, k), 1e-14);
    }
  }
}

TEST(Kinematics, BaseTwistDerivativeInClosedFormMatchesJets) {
  // d[v_0; w_0]/dq at fixed qd from computeBaseTwistDerivative equals the Jet derivative of
  // baseTwist seeded on q, at random configurations and rates: on the paper robot (coordinate
  // axes), odd6 (turned joint origins and inertial frames, general axes, a fixed camera mid-arm)
  // and hex3.
  using Jet = ceres::Jet<double, 6>;
  for (const std::string& file : {test::paperRobotPath(), test::sourcePath("tests/data/odd6.urdf"),
                                  test::sourcePath("tests/data/hex3.urdf")}) {
    const RobotModel model = loadRobotUrdfFile(file).model;
    const int n = model.nq();
    ASSERT_LE(n, 6) << file;
    const RobotModelTpl<Jet> mj = model.cast<Jet>();
    KinematicsData d(model);
    KinematicsDataTpl<Jet> dj(mj);
    std::mt19937 rng(11);
    for (int trial = 0; trial < 5; ++trial) {
      const VecX<double> q = randomVector(rng, n, -2, 2), qd = randomVector(rng, n, -1, 1);
      VecX<Jet> qj(n), qdj(n);
      for (int i = 0; i < n; ++i) {
        qj[i] = Jet(q[i], i);
        qdj[i] = Jet(qd[i]);
      }
      const BaseTwist<Jet> twj = baseTwist(mj, dj, qj, qdj);
      forwardKinematics(model, d, q);
      computeMomentumMatrices(model, d);
      computeBaseTwistDerivative(model, d, qd);
      double scale = 0;
      for (int r = 0; r < 3; ++r)
        scale = std::max({scale, twj.linear[r].v.head(n).cwiseAbs().maxCoeff(), twj.angular[r].v.head(n).cwiseAbs().maxCoeff()});
      ASSERT_GT(scale, 1e-3) << file;  // a non-trivial derivative
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < n; ++k) {
          EXPECT_NEAR(d.dtwist_dq(r, k), twj.linear[r].v[k], 1e-13 * scale) << file << ": v_0 row " << r << ", q_" << k;
          EXPECT_NEAR(d.dtwist_dq(3 + r, k), twj.angular[r].v[k], 1e-13 * scale) << file << ": w_0 row " << r << ", q_" << k;
        }
    }
  }
  const RobotModel m = paperRobot();
  KinematicsData d(m);
  computeBaseTwistDerivative(m, d, VecX<double>::Ones(6), BaseMode::Fixed);
  EXPECT_EQ(d.dtwist_dq, Mat6X<double>::Zero(6, 6));
  EXPECT_THROW(computeBaseTwistDerivative(m, d, VecX<double>::Ones(5)), std::invalid_argument);
}

TEST(Kinematics, TwoBodyPlanarClosedForm) {
  // Base (m0, Izz0) and one link about the z axis through the base CoM, link CoM at distance l:
  // zero angular momentum gives w0 = -(I1 + mu l^2) / (I0 + I1 + mu l^2) qd, mu = m0 m1 / (m0 + m1).
  const double m0 = 5, I0 = 0.8, m1 = 2, I1 = 0.05, l = 0.7;
  const std::string xml = test::kPlanarTwoBodyUrdf;
  const RobotModel m = loadRobotUrdfString(xml, "planar.urdf").model;
  KinematicsData d(m);
  const double mu = m0 * m1 / (m0 + m1);
  for (double q : {0.0, 0.4, 2.0}) {
    VecX<double> qv(1), qd(1);
    qv << q;
    qd << 0.3;
    const BaseTwist<double> tw = baseTwist(m, d, qv, qd);
    const double expected = -(I1 + mu * l * l) / (I0 + I1 + mu * l * l) * 0.3;
    EXPECT_NEAR(tw.angular.z(), expected, 1e-15);
    EXPECT_NEAR(tw.angular.x(), 0.0, 1e-15);
    EXPECT_NEAR(tw.angular.y(), 0.0, 1e-15);
    // Base CoM velocity in B: the base CoM circles the (fixed) system CoM.
    const double theta1_dot = expected + 0.3;
    const Vec3<double> e_perp(-std::sin(q), std::cos(q), 0);
    // r0 = r_g - (m1/M) l e(theta1) with r_g fixed, so in B: v0 = -(m1/M) l theta1_dot e_perp(q).
    const Vec3<double> v_expected = -(m1 / (m0 + m1)) * l * theta1_dot * e_perp;
    EXPECT_LT((tw.linear - v_expected).norm(), 1e-15);
  }
}

// `edit` must throw std::invalid_argument whose message holds `fragment`.
template <typename Edit>
void expectEditError(Edit edit, const std::string& fragment) {
  try {
    edit();
    ADD_FAILURE() << "expected std::invalid_argument mentioning '" << fragment << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(RobotEdits, PayloadIsMergedByTheParallelAxisTheorem) {
  const RobotModel m = paperRobot();
  const double mp = 2.5;
  const RobotModel p = withPayload(m, mp);
  const BodyInertia<double>& a = m.links.back();
  const BodyInertia<double>& b = p.links.back();
  const Vec3<double> pe = m.link_to_end_effector.t;
  // Inertia about the link frame's origin, from a body's CoM inertia (parallel-axis theorem).
  auto aboutOrigin = [](double mass, const Vec3<double>& c, const Mat3<double>& Ic) {
    return Mat3<double>(Ic + mass * (c.squaredNorm() * Mat3<double>::Identity() - c * c.transpose()));
  };
  const double tol = 1e-13 * (a.mass + mp);
  EXPECT_NEAR(b.mass, a.mass + mp, tol);
  EXPECT_LT((b.mass * b.com - (a.mass * a.com + mp * pe)).norm(), tol);
  const Mat3<double> expected = aboutOrigin(a.mass, a.com, a.inertia) + aboutOrigin(mp, pe, Mat3<double>::Zero());
  EXPECT_LT((aboutOrigin(b.mass, b.com, b.inertia) - expected).norm(), 1e-13 * expected.norm());
  for (int i = 0; i + 1 < m.nq(); ++i) EXPECT_EQ(p.links[i].mass, m.links[i].mass);
  const RobotModel same = withPayload(m, 0);
  EXPECT_EQ(same.links.back().mass, a.mass);
  EXPECT_EQ(same.links.back().com, a.com);
  EXPECT_EQ(same.links.back().inertia, a.inertia);
}

TEST(RobotEdits, BadValuesAndResultsTooLargeForDoublesAreRefused) {
  const RobotModel m = paperRobot();
  EXPECT_EQ(scaleProblem(m), "");
  expectEditError([&] { withPayload(m, -1); }, "mass must be finite and >= 0");
  expectEditError([&] { withPayload(m, std::nan("")); }, "mass must be finite and >= 0");
  // Each value finite, the robot not: M R^2 overflows for R > sqrt(DBL_MAX / 1e308) = 1.34 m, and
  // the end effector alone is 1.5 m from the base CoM at q = 0 (`aerom robot`).
  expectEditError([&] { withPayload(m, 1e308); }, "too large for doubles");

  BodyChange mass;
  mass.mass = 0.0;
  expectEditError([&] { withBody(m, 3, mass); }, "mass must be > 0 and finite");
  mass.mass = 1e308;
  expectEditError([&] { withBody(m, 3, mass); }, "too large for doubles");
  mass.mass = 7.0;
  expectEditError([&] { withBody(m, 7, mass); }, "index must be 0 (base) .. 6, got 7");
  expectEditError([&] { withBody(m, -1, mass); }, "got -1");
  const RobotModel heavier = withBody(m, 3, mass);
  EXPECT_EQ(heavier.links[2].mass, 7.0);
  EXPECT_NEAR(heavier.totalMass() - m.totalMass(), 7.0 - m.links[2].mass, 1e-12);

  BodyChange com;
  com.com = Vec3<double>(0.1, 0, 0);
  expectEditError([&] { withBody(m, 0, com); }, "base CoM");
  com.com = Vec3<double>(std::nan(""), 0, 0);
  expectEditError([&] { withBody(m, 2, com); }, "com: not finite");

  BodyChange inertia;
  inertia.inertia = Mat3<double>::Identity();
  (*inertia.inertia)(0, 1) = 0.1;  // not symmetric
  expectEditError([&] { withBody(m, 1, inertia); }, "finite and symmetric");
  inertia.inertia = Vec3<double>(1, 1, -1).asDiagonal();
  expectEditError([&] { withBody(m, 1, inertia); }, "positive definite");
}

}  // namespace
}  // namespace aerom
