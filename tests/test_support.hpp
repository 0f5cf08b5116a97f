// Shared helpers of the tests: paths, random states, running the aerom program.
#pragma once

#include <array>
#include <cstdio>
#include <random>
#include <string>

#include "aerom/kinematics.hpp"

namespace aerom::test {

inline std::string sourcePath(const std::string& rel) { return std::string(AEROM_SOURCE_DIR) + "/" + rel; }
inline std::string paperRobotPath() { return sourcePath("examples/robots/zhao2022_aerom.urdf"); }
inline RobotModel paperRobot() { return loadRobotUrdfFile(paperRobotPath()).model; }

/// Paper case 2 inputs with a tiny swarm (a whole plan in well under a second), without the
/// `robot:` line (the tests prepend the robot's path).
inline const std::string kSmallCase = R"(name: small
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
limits:
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
search:
  particles: 6
  iterations: 15
  threads: 1
integrator:
  steps: 20
  quadrature_panels: 5
refine:
  candidates: 1
  steps: 30
  quadrature_panels: 6
)";

inline Eigen::VectorXd randomVector(std::mt19937& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> d(lo, hi);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = d(rng);
  return v;
}

/// Degrees to radians, element-wise.
inline Eigen::VectorXd deg(std::initializer_list<double> v) {
  Eigen::VectorXd x(v.size());
  int i = 0;
  for (double d : v) x[i++] = d * M_PI / 180.0;
  return x;
}

/// A base (m0 = 5 kg, Izz0 = 0.8 kg m^2) and one link turning about the z axis through the base CoM,
/// link CoM at l = 0.7 m (m1 = 2 kg, Izz1 = 0.05 kg m^2): the planar case with a closed form,
/// w0 = -(I1 + mu l^2) / (I0 + I1 + mu l^2) qdot, mu = m0 m1 / (m0 + m1).
inline const char* kPlanarTwoBodyUrdf = R"(<robot name="planar">
    <link name="b"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="0.8"/></inertial></link>
    <joint name="j" type="continuous"><parent link="b"/><child link="l"/><axis xyz="0 0 1"/></joint>
    <link name="l"><inertial><origin xyz="0.7 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link></robot>)";

struct CommandResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

/// Runs `aerom ARGS` through the shell, capturing both streams; killed after `timeout_s` seconds
/// when that is > 0 (coreutils' timeout: exit 124), for a command that once did not end.
inline CommandResult runAerom(const std::string& args, int timeout_s = 0) {
  const std::string cmd = (timeout_s > 0 ? "timeout " + std::to_string(timeout_s) + " " : std::string()) +
                          std::string(AEROM_EXECUTABLE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  CommandResult r{-1, ""};
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace aerom::test
