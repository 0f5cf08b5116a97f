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

inline Eigen::VectorXd randomVector(std::mt19937& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> d(lo, hi);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = d(rng);
  return v;
}

struct CommandResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

/// Runs `aerom ARGS` through the shell, capturing both streams.
inline CommandResult runAerom(const std::string& args) {
  const std::string cmd = std::string(AEROM_EXECUTABLE) + " " + args + " 2>&1";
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
