// `aerom robot` and `aerom base-twist`.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>

#include "aerom/collision.hpp"
#include "aerom/kinematics.hpp"
#include "commands.hpp"
#include "io.hpp"

namespace aerom::app {
namespace {


// The collision shapes and the pairs a collision constraint checks (docs/collision.md), each with
// its signed distance at q = 0.
void printCollisionPairs(std::ostream& o, const LoadedRobot& loaded) {
  const RobotModel& m = loaded.model;
  std::vector<int> stand_ins;
  bool base_solid = false;
  for (const auto& s : loaded.collisions) {
    if (s.stand_in) stand_ins.push_back(s.body);
    base_solid = base_solid || s.body == 0;
  }
  o << "  collision: " << loaded.collisions.size() - stand_ins.size() << " <collision> shape(s)";
  if (!stand_ins.empty()) {
    o << ", capsule stand-ins for body";
    for (int b : stand_ins) o << ' ' << b;
    o << " (no <collision>)";
  }
  if (!base_solid) o << ", the base has none (not checked)";
  try {
    const CollisionModel cm(m, loaded.collisions);
    CollisionData data(m, cm);
    computeDistances(m, cm, data, VecX<double>::Zero(m.nq()), Placement<double>::Identity());
    o << "; " << cm.pairs().size() << " pairs of non-adjacent bodies, signed distance at q = 0:\n";
    for (size_t k = 0; k < cm.pairs().size(); ++k)
      o << "    " << cm.pairs()[k].name << "  " << data.pairs[k].distance << " m\n";
  } catch (const std::invalid_argument& e) {
    o << "; no distance checks: " << e.what() << "\n";
  }
}

void printRobot(const std::string& file, bool strict, const std::string& ee, const std::vector<std::string>& lock) {
  RobotLoadOptions opt = lockedOptions(lock);
  opt.strict = strict;
  opt.end_effector = ee;
  const LoadedRobot loaded = loadRobotUrdfFile(file, opt);
  const RobotModel& m = loaded.model;
  std::ostringstream o;
  o << std::setprecision(6);
  o << "robot " << m.name << " (" << file << ")\n";
  // A continuous joint is loaded as a revolute one whose limits are -inf and +inf (urdf.hpp).
  const auto continuous = std::count_if(m.joints.begin(), m.joints.end(), [](const auto& j) {
    return std::isinf(j.lower) && std::isinf(j.upper);
  });
  o << "  bodies: " << m.nq() + 1 << " (base + " << m.nq() << " links), joints: " << m.nq() - continuous << " revolute";
  if (continuous > 0) o << ", " << continuous << " continuous";
  o << "\n";
  if (!lock.empty()) {
    o << "  locked (fixed at 0):";
    for (const auto& j : lock) o << " '" << j << "'";
    o << "\n";
  }
  o << "  total mass: " << m.totalMass() << " kg\n";
  // The whole tensor: a base whose URDF inertia has products (or an inertial rpy, or fixed links
  // merged into it) is not diagonal in the base axes.
  const auto inertia = [](const Mat3<double>& I) {
    std::ostringstream s;
    s << "inertia (ixx, iyy, izz; ixy, ixz, iyz) (" << I(0, 0) << ", " << I(1, 1) << ", " << I(2, 2) << "; " << I(0, 1)
      << ", " << I(0, 2) << ", " << I(1, 2) << ") kg m^2 about its CoM";
    return s.str();
  };
  o << "  body 0 (base '" << m.base_link << "'): mass " << m.base.mass << " kg, " << inertia(m.base.inertia)
    << " (the base frame's origin), base axes\n";
  for (int i = 0; i < m.nq(); ++i) {
    const auto& j = m.joints[i];
    const auto& b = m.links[i];
    o << "  body " << i + 1 << " ('" << j.child_link << "'): mass " << b.mass << " kg, CoM (" << b.com.x() << ", "
      << b.com.y() << ", " << b.com.z() << ") m in link frame, " << inertia(b.inertia) << ", link axes\n";
    o << "    joint '" << j.name << "': axis (" << j.axis.x() << ", " << j.axis.y() << ", " << j.axis.z()
      << "), limits [" << j.lower * kDegPerRad << ", " << j.upper * kDegPerRad << "] deg";
    if (j.velocity_limit > 0) o << ", velocity " << j.velocity_limit << " rad/s";
    if (j.effort_limit > 0) o << ", effort " << j.effort_limit << " N m";
    o << "\n";
  }
  o << "  frames:";
  for (const auto& f : loaded.frames) o << ' ' << f;
  o << "\n";
  // The bodies drawn without a <visual>: as their <collision> shapes (link named), or a stand-in.
  std::set<int> from_collision, stand_ins;
  size_t own = 0;
  for (const auto& s : loaded.visuals) {
    if (!s.stand_in)
      ++own;
    else
      (s.link.empty() ? stand_ins : from_collision).insert(s.body);
  }
  o << "  drawing: " << own << " <visual> shape(s)";
  if (!from_collision.empty()) {
    o << ", drawn as their <collision> shapes: body";
    for (int b : from_collision) o << ' ' << b;
  }
  if (!stand_ins.empty()) {
    o << ", stand-ins for body";
    for (int b : stand_ins) o << ' ' << b;
  }
  if (!stand_ins.empty() || !from_collision.empty()) o << " (no <visual>)";
  o << "\n";
  printCollisionPairs(o, loaded);
  const auto& T = m.link_to_end_effector;
  o << "  end effector: '" << m.end_effector_frame << "' at (" << T.t.x() << ", " << T.t.y() << ", " << T.t.z()
    << ") m in the frame of body " << m.endEffectorBody()
    << (m.endEffectorBody() == m.nq() ? " (the last link)" : " (joints after it do not move it)") << "\n";
  KinematicsData data(m);
  forwardKinematics(m, data, VecX<double>::Zero(m.nq()));
  o << "  at q = 0: system CoM (" << data.system_com.x() << ", " << data.system_com.y() << ", "
    << data.system_com.z() << ") m, end effector (" << data.end_effector.t.x() << ", " << data.end_effector.t.y()
    << ", " << data.end_effector.t.z() << ") m, in the base frame\n";
  o << "validation: " << (loaded.warnings.empty() ? "no findings" : std::to_string(loaded.warnings.size()) + " warning(s)")
    << "\n";
  for (const auto& w : loaded.warnings) o << "  warning: " << w << "\n";
  std::cout << o.str();
}

void baseTwistBatch(const std::string& robot_file, const std::vector<std::string>& lock, const std::string& states_file,
                    const std::string& out_file, bool fixed) {
  const RobotModel m = loadRobotUrdfFile(robot_file, lockedOptions(lock)).model;
  const int n = m.nq();
  const CsvTable in = readCsv(states_file);
  std::vector<std::string> expected;
  for (int i = 1; i <= n; ++i) expected.push_back("q" + std::to_string(i));
  for (int i = 1; i <= n; ++i) expected.push_back("qd" + std::to_string(i));
  if (in.header != expected) {
    std::string want;
    for (const auto& h : expected) want += (want.empty() ? "" : ",") + h;
    throw InputError(states_file + ": header: expected '" + want + "' for a " + std::to_string(n) +
                     "-joint robot (q in rad, qd in rad/s)");
  }
  KinematicsData data(m);
  std::ostringstream o;
  o << "wx,wy,wz,vx,vy,vz\n";
  for (std::size_t r = 0; r < in.rows.size(); ++r) {
    const Eigen::Map<const VecX<double>> q(in.rows[r].data(), n), qd(in.rows[r].data() + n, n);
    const BaseTwist<double> tw = baseTwist(m, data, q, qd, fixed ? BaseMode::Fixed : BaseMode::Free);
    // Finite inputs can still overflow (qd of 1e308 times the momentum map): refused before
    // anything is written.
    if (!tw.angular.allFinite() || !tw.linear.allFinite())
      throw InputError(states_file + ": line " + std::to_string(in.lines[r]) +
                       ": the base twist is not finite (q or qd too large for doubles)");
    o << formatDouble(tw.angular.x()) << ',' << formatDouble(tw.angular.y()) << ',' << formatDouble(tw.angular.z())
      << ',' << formatDouble(tw.linear.x()) << ',' << formatDouble(tw.linear.y()) << ','
      << formatDouble(tw.linear.z()) << '\n';
  }
  if (out_file.empty())
    std::cout << o.str();
  else
    writeFileAtomic(out_file, o.str());
}

}  // namespace

void registerRobotCommands(CLI::App& app) {
  auto* robot = app.add_subcommand("robot", "Load a URDF, print its summary and validation findings");
  static std::string file, ee;
  static std::vector<std::string> lock;
  static bool strict = false;
  robot->add_option("file", file, "robot URDF")->required();
  addLockOption(robot, lock);
  robot->add_flag("--strict", strict, "treat the warnings (triangle inequality, massless links) as errors");
  robot->add_option("--end-effector", ee, "end-effector link or frame (default: tip frame of the last link)");
  robot->callback([] { printRobot(file, strict, ee, lock); });

  auto* bt = app.add_subcommand("base-twist",
                                "Base body twist from momentum conservation for a batch of joint states");
  static std::string robot_file, states, out;
  static std::vector<std::string> bt_lock;
  static std::string mode = "free";
  bt->add_option("--robot", robot_file, "robot URDF")->required();
  addLockOption(bt, bt_lock);
  bt->add_option("--states", states, "CSV with header q1..qn,qd1..qdn (rad, rad/s)")->required();
  bt->add_option("--out", out, "output CSV (default: standard output)");
  bt->add_option("--mode", mode, "free (momentum conserved) or fixed (base held, zero twist)")
      ->check(CLI::IsMember({"free", "fixed"}));
  bt->callback([] { baseTwistBatch(robot_file, bt_lock, states, out, mode == "fixed"); });
}

}  // namespace aerom::app
