#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "aerom/planning.hpp"
#include "aerom/planning/output_dir.hpp"

namespace aerom {

std::string readTextFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read failed");
  return ss.str();
}

std::string formatDouble(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}



std::string trajectoryCsv(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                          const BasePoseSolution& solution, BaseMode mode, const Vec3<double>& gravity_base) {
  const int n = model.nq();
  std::ostringstream o;
  o << "t";
  for (const char* prefix : {"q", "qd", "qdd"})
    for (int i = 1; i <= n; ++i) o << ',' << prefix << i;
  o << ",px,py,pz,qw,qx,qy,qz,roll,pitch,yaw,ee_px,ee_py,ee_pz";
  for (int i = 1; i <= n; ++i) o << ",tau" << i;
  o << '\n';
  KinematicsData data(model);
  VecX<double> q(n), qd(n), qdd(n);
  auto put = [&o](double v) {
    if (!std::isfinite(v)) throw std::runtime_error("trajectory.csv: a value is not finite");
    o << ',' << formatDouble(v);
  };
  for (size_t k = 0; k < solution.time.size(); ++k) {
    const double t = solution.time[k];
    trajectory.evaluate(t, &q, &qd, &qdd);
    forwardKinematics(model, data, q);
    const Eigen::Quaterniond a = solution.pose[k].attitude.normalized();
    const Mat3<double> R = a.toRotationMatrix();
    const Vec3<double>& p = solution.pose[k].position;
    const Vec3<double> rpy = rpyFromRotation<double>(R) * kDegPerRad;
    const Vec3<double> ee = p + R * data.end_effector.t;
    o << formatDouble(t);
    for (int i = 0; i < n; ++i) put(q[i]);
    for (int i = 0; i < n; ++i) put(qd[i]);
    for (int i = 0; i < n; ++i) put(qdd[i]);
    for (int i = 0; i < 3; ++i) put(p[i]);
    put(a.w());
    put(a.x());
    put(a.y());
    put(a.z());
    for (int i = 0; i < 3; ++i) put(rpy[i]);
    for (int i = 0; i < 3; ++i) put(ee[i]);
    const JointTorques torques = jointTorques(model, q, qd, qdd, mode, gravity_base);
    for (int i = 0; i < n; ++i) put(torques.tau[i]);
    o << '\n';
  }
  return o.str();
}

namespace {
double finiteForCsv(double v, const char* file, const char* column) {
  if (!std::isfinite(v)) throw std::runtime_error(std::string(file) + ": column " + column + " is not finite");
  return v;
}
}  // namespace

void writePlanFolder(const PlanningCase& c, const PlanReport& report, const std::string& dir) {
  OutputDir out(dir);
  out.add("summary.json", report.summary.toJson().dump(2) + "\n");
  const PlanningProblem& p = c.refine_problem;
  out.add("trajectory.csv", trajectoryCsv(*c.robot, report.trajectory, report.solution, p.mode, p.gravityInBase()));
  out.add("trajectory.json", trajectoryFileJson(report.trajectory, p.base_initial, p.mode, p.gravity));
  out.add("convergence.csv", convergenceCsv(report.convergence));
  out.add("refine_convergence.csv", refineConvergenceCsv(report.refine_convergence));
  out.commit();
}

std::string convergenceCsv(const std::vector<IterationRecord>& history) {
  std::ostringstream out;
  // best_objective and best_violation: empty where an algorithm does not split the best score (a
  // user's SearchAlgorithm may leave them NaN; aerom's all split it); written when known, then
  // checked finite like the others.
  const auto part = [](double v, const char* column) {
    return std::isnan(v) ? std::string() : formatDouble(finiteForCsv(v, "convergence.csv", column));
  };
  out << "iteration,best,mean,diversity,evaluations,best_objective,best_violation\n";
  for (const auto& h : history)
    out << h.iteration << ',' << formatDouble(finiteForCsv(h.best, "convergence.csv", "best")) << ','
        << formatDouble(finiteForCsv(h.mean, "convergence.csv", "mean")) << ','
        << formatDouble(finiteForCsv(h.diversity, "convergence.csv", "diversity")) << ',' << h.evaluations << ','
        << part(h.best_objective, "best_objective") << ',' << part(h.best_violation, "best_violation") << '\n';
  return out.str();
}

std::string refineConvergenceCsv(const std::vector<RefineProgress>& history) {
  std::ostringstream out;
  out << "evaluation,phase,objective,constraint_violation\n";
  for (const auto& h : history)
    out << h.evaluation << ',' << h.phase << ','
        << formatDouble(finiteForCsv(h.objective, "refine_convergence.csv", "objective")) << ','
        << formatDouble(finiteForCsv(h.constraint_violation, "refine_convergence.csv", "constraint_violation")) << '\n';
  return out.str();
}

BasePose<double> basePoseFromRpyDeg(const Vec3<double>& position_m, const Vec3<double>& rpy_deg) {
  BasePose<double> p;
  p.position = position_m;
  p.attitude = Eigen::Quaterniond(rotationFromRpy<double>(Vec3<double>(rpy_deg * kRadPerDeg)));
  return p;
}

Vec3<double> rpyDegrees(const BasePose<double>& pose) {
  return rpyFromRotation<double>(Mat3<double>(pose.attitude.normalized().toRotationMatrix())) * kDegPerRad;
}

nlohmann::json poseJson(const BasePose<double>& pose) {
  const Eigen::Quaterniond a = pose.attitude.normalized();
  const Mat3<double> R = a.toRotationMatrix();
  const Vec3<double> rpy = rpyDegrees(pose);
  const Vec3<double> rv = logSO3<double>(R);
  return {{"position_m", {pose.position.x(), pose.position.y(), pose.position.z()}},
          {"quaternion_wxyz", {a.w(), a.x(), a.y(), a.z()}},
          {"rpy_deg", {rpy.x(), rpy.y(), rpy.z()}},
          {"rotation_vector_rad", {rv.x(), rv.y(), rv.z()}}};
}

}  // namespace aerom
