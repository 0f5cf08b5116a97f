// TRAJ.json: a Bezier joint trajectory and the initial base pose (schema in docs/file-formats.md).
//   {"T": seconds > 0, "degree": m >= 1,
//    "control_points": [[P_10 .. P_1m], ..., [P_n0 .. P_nm]]   (one row per joint, rad),
//    "base_initial": {"position": [x, y, z] (m), "rpy_deg": [roll, pitch, yaw] (deg)}}   (optional)
#pragma once

#include <string>

#include "aerom/integrators.hpp"

namespace aerom::app {

struct TrajectoryFile {
  BezierTrajectory<double> trajectory;
  BasePose<double> base_initial;
};

/// Parses and validates; every error names the file and the field. `joints` is the robot's count.
TrajectoryFile readTrajectoryFile(const std::string& path, int joints);

}  // namespace aerom::app
