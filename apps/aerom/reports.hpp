// Output formats shared by simulate and plan: trajectory.csv and pose summaries.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "aerom/integrators.hpp"

namespace aerom::app {

/// trajectory.csv: t,q1..qn,qd1..qdn,qdd1..qddn,px,py,pz,qw,qx,qy,qz,roll,pitch,yaw,ee_px,ee_py,ee_pz
/// (s, rad, rad/s, rad/s^2, m, unit quaternion, deg with R = Rz(yaw) Ry(pitch) Rx(roll), m), inertial
/// frame, 17 significant digits. The quaternion is written normalized.
std::string trajectoryCsv(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                          const BasePoseSolution& solution);

/// {"position_m", "quaternion_wxyz", "rpy_deg", "rotation_vector_rad"} of a base pose.
nlohmann::json poseJson(const BasePose<double>& pose);

}  // namespace aerom::app
