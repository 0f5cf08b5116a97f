#include <cmath>
#include <set>
#include <vector>
#include <nlohmann/json.hpp>

#include "aerom/planning.hpp"

namespace aerom {
namespace {

using nlohmann::json;

double number(const json& v, const std::string& path, const std::string& field) {
  if (!v.is_number()) throw InputError(path + ": " + field + ": expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(path + ": " + field + ": not finite");
  return x;
}

Vec3<double> vec3(const json& v, const std::string& path, const std::string& field) {
  if (!v.is_array() || v.size() != 3) throw InputError(path + ": " + field + ": expected an array of 3 numbers");
  return Vec3<double>(number(v[0], path, field + "[0]"), number(v[1], path, field + "[1]"),
                      number(v[2], path, field + "[2]"));
}

}  // namespace

Eigen::VectorXd caseDecisionOf(const BezierTrajectory<double>& traj, const BezierFormulation& f, double T,
                               const std::string& source) {
  if (traj.degree() != f.degree())
    throw InputError(source + ": degree " + std::to_string(traj.degree()) + ", the case's trajectory has " +
                     std::to_string(f.degree()));
  if (std::abs(traj.duration() - T) > 1e-12 * T)
    throw InputError(source + ": T " + formatDouble(traj.duration()) + " s, the case's T_s is " + formatDouble(T));
  const Eigen::VectorXd x = f.decisionFromControlPoints(traj.controlPoints());
  if ((f.controlPoints(x.data()) - traj.controlPoints()).cwiseAbs().maxCoeff() > 0)
    throw InputError(source + ": not of the case's formulation (its pinned control points differ from q0_deg" +
                     std::string(f.freeEnd() ? "" : " or qf_deg") + ")");
  return x;
}

TrajectoryFile readTrajectoryFile(const std::string& path, int joints) {
  return parseTrajectoryJson(readTextFile(path), path, joints);
}

TrajectoryFile parseTrajectoryJson(const std::string& text, const std::string& path, int joints) {
  json j;
  // Duplicate keys are refused (nlohmann keeps the last one silently): the parser callback sees
  // every key with its depth.
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const json::parser_callback_t cb = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.resize(static_cast<size_t>(depth) + 2);
    if (event == json::parse_event_t::object_end && static_cast<size_t>(depth) + 1 < keys.size())
      keys[static_cast<size_t>(depth) + 1].clear();
    if (event == json::parse_event_t::key) {
      if (keys.size() <= static_cast<size_t>(depth)) keys.resize(static_cast<size_t>(depth) + 1);
      if (!keys[static_cast<size_t>(depth)].insert(parsed.get<std::string>()).second && duplicate.empty())
        duplicate = parsed.get<std::string>();
    }
    return true;
  };
  try {
    // nlohmann accepts NaN only as a literal it rejects; "NaN" strings fail as non-numbers below.
    j = json::parse(text, cb);
  } catch (const json::exception& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  if (!duplicate.empty()) throw InputError(path + ": " + duplicate + ": duplicate key");
  if (!j.is_object()) throw InputError(path + ": expected a JSON object");
  for (const auto& [key, _] : j.items())
    if (key != "T" && key != "degree" && key != "control_points" && key != "base_initial" && key != "mode" &&
        key != "gravity_m_s2")
      throw InputError(path + ": " + key +
                       ": unknown field (expected T, degree, control_points, base_initial, mode, gravity_m_s2)");
  if (!j.contains("T")) throw InputError(path + ": T: missing (maneuver time, s)");
  const double T = number(j["T"], path, "T");
  if (!(T >= kMinManeuverTime && T <= kMaxManeuverTime))
    throw InputError(path + ": T: must be in [" + formatDouble(kMinManeuverTime) + ", " + formatDouble(kMaxManeuverTime) +
                     "] s (got " + formatDouble(T) + ")");
  if (!j.contains("degree") || !j["degree"].is_number_integer())
    throw InputError(path + ": degree: missing or not an integer");
  // Read as 64-bit and range-checked: get<int>() would wrap 4294967301 to 5.
  const long long m_wide = j["degree"].is_number_unsigned() && j["degree"].get<unsigned long long>() > 1000000ULL
                               ? 1000000LL
                               : j["degree"].get<long long>();
  if (m_wide < 1 || m_wide > kMaxBezierDegree)
    throw InputError(path + ": degree: must be in 1.." + std::to_string(kMaxBezierDegree));
  const int m = static_cast<int>(m_wide);
  if (!j.contains("control_points") || !j["control_points"].is_array())
    throw InputError(path + ": control_points: missing or not an array of rows");
  const json& cp = j["control_points"];
  if (static_cast<int>(cp.size()) != joints)
    throw InputError(path + ": control_points: " + std::to_string(cp.size()) + " rows, the robot has " +
                     std::to_string(joints) + " joints (one row per joint)");
  Eigen::MatrixXd P(joints, m + 1);
  for (int i = 0; i < joints; ++i) {
    const std::string f = "control_points[" + std::to_string(i) + "]";
    if (!cp[i].is_array() || static_cast<int>(cp[i].size()) != m + 1)
      throw InputError(path + ": " + f + ": expected " + std::to_string(m + 1) + " numbers (degree + 1)");
    for (int k = 0; k <= m; ++k) P(i, k) = number(cp[i][k], path, f + "[" + std::to_string(k) + "]");
  }
  BasePose<double> base;
  if (j.contains("base_initial")) {
    const json& b = j["base_initial"];
    if (!b.is_object()) throw InputError(path + ": base_initial: expected an object");
    for (const auto& [key, _] : b.items())
      if (key != "position_m" && key != "rpy_deg")
        throw InputError(path + ": base_initial." + key + ": unknown field (expected position_m, rpy_deg)");
    const Vec3<double> position =
        b.contains("position_m") ? vec3(b["position_m"], path, "base_initial.position_m") : Vec3<double>::Zero();
    const Vec3<double> rpy_deg =
        b.contains("rpy_deg") ? vec3(b["rpy_deg"], path, "base_initial.rpy_deg") : Vec3<double>::Zero();
    base = basePoseFromRpyDeg(position, rpy_deg);
  }
  std::optional<BaseMode> mode;
  if (j.contains("mode")) {
    const json& mj = j["mode"];
    if (!mj.is_string() || (mj.get<std::string>() != "free" && mj.get<std::string>() != "fixed"))
      throw InputError(path + ": mode: expected \"free\" or \"fixed\"");
    mode = baseModeFromName(mj.get<std::string>());
  }
  Vec3<double> gravity = Vec3<double>::Zero();
  if (j.contains("gravity_m_s2")) {
    gravity = vec3(j["gravity_m_s2"], path, "gravity_m_s2");
    if (mode != BaseMode::Fixed && !gravity.isZero(0))
      throw InputError(path + ": gravity_m_s2: needs \"mode\": \"fixed\" (" + kFreeBaseGravityReason + ")");
  }
  return TrajectoryFile{BezierTrajectory<double>(P, T), base, mode, gravity};
}

const char* versionString() { return AEROM_VERSION; }

std::string trajectoryFileJson(const BezierTrajectory<double>& trajectory, const BasePose<double>& base_initial,
                               BaseMode mode, const Vec3<double>& gravity) {
  const Eigen::MatrixXd& P = trajectory.controlPoints();
  if (!P.allFinite() || !base_initial.position.allFinite() || !base_initial.attitude.coeffs().allFinite() ||
      !gravity.allFinite())
    throw std::runtime_error("trajectory.json: a control point, the initial pose or gravity is not finite");
  json cp = json::array();
  for (int i = 0; i < P.rows(); ++i) {
    json row = json::array();
    for (int k = 0; k < P.cols(); ++k) row.push_back(P(i, k));
    cp.push_back(row);
  }
  const Vec3<double> rpy =
      rpyFromRotation<double>(base_initial.attitude.normalized().toRotationMatrix()) * kDegPerRad;
  json j = {{"T", trajectory.duration()},
                  {"degree", trajectory.degree()},
                  {"control_points", cp},
                  {"mode", baseModeName(mode)},
                  {"base_initial",
                   {{"position_m", {base_initial.position.x(), base_initial.position.y(), base_initial.position.z()}},
                    {"rpy_deg", {rpy.x(), rpy.y(), rpy.z()}}}}};
  if (!gravity.isZero(0)) j["gravity_m_s2"] = {gravity.x(), gravity.y(), gravity.z()};
  return j.dump(2) + "\n";
}

}  // namespace aerom
