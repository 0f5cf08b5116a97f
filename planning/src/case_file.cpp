#include "aerom/planning.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>

#include "aerom/kinematics.hpp"
#include "aerom/refine/limit_scale.hpp"

namespace aerom {
namespace {

// Work caps: a case file must describe a plan that ends. Counted in integration segments (a step
// of the base-pose integrator or a quadrature node, per evaluation), about 2 us each on one core
// (Magnus6, 6 joints; case2-general's search: 9030 evaluations x 42 segments in 0.8 CPU s), so
// the cap of 1e9 is about half an hour of one core for the search, and again for the refine. The
// examples use at most 1e6. The per-field maxima keep each number far from the int range.
constexpr double kMaxWorkUnits = 1e9;
constexpr long long kMaxParticles = 100000, kMaxIterations = 1000000, kMaxSteps = kMaxFixedSteps, kMaxPanels = 100000;
// The search iterations of the general formulation by default (a screening; see parseCase).
constexpr int kGeneralFormulationSearchIterations = 1;

// "PRODUCT = W exceeds the work cap of 1e+09 (...)" when work > kMaxWorkUnits, else empty.
std::string overWorkCap(const std::string& product, double work) {
  if (!(work > kMaxWorkUnits)) return "";
  char b[160];
  std::snprintf(b, sizeof b, " = %.3g exceeds the work cap of %.3g (about half an hour on one core): lower one of them",
                work, kMaxWorkUnits);
  return product + b;
}


// A YAML mapping read field by field; remembers which keys were used so unknown ones are errors.
class Fields {
 public:
  Fields(const YAML::Node& node, std::string file, std::string prefix) : n_(node), file_(std::move(file)), prefix_(std::move(prefix)) {
    if (!n_.IsMap()) fail("", "expected a mapping");
    // yaml-cpp keeps a repeated key; which value would win is not something to leave to chance.
    std::set<std::string> seen;
    for (const auto& kv : n_) {
      if (!kv.first.IsScalar()) fail("", "keys must be plain names");
      const std::string k = kv.first.as<std::string>();
      if (!seen.insert(k).second) fail(k, "duplicate key");
    }
  }
  Fields(const Fields&) = default;
  // A moved-from section has handed its keys on: only the new owner checks them.
  Fields(Fields&& o) noexcept
      : n_(o.n_), file_(std::move(o.file_)), prefix_(std::move(o.prefix_)), used_(std::move(o.used_)), finished_(o.finished_) {
    o.finished_ = true;
  }
  Fields& operator=(const Fields&) = delete;
  ~Fields() noexcept(false) {
    if (std::uncaught_exceptions() > 0 || finished_) return;
    finish();
  }
  /// The unknown-key check, at once. Sections that live to the end of parseCase call it before
  /// the result is built: a destructor that throws after the return value exists would leak it
  /// with compilers that do not destroy it then (CWG 2176; found by fuzz_case_file).
  void finish() {
    finished_ = true;
    for (const auto& kv : n_) {
      const std::string k = kv.first.as<std::string>();
      if (!used_.count(k)) fail(k, "unknown key");
    }
  }
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw InputError(file_ + ": " + name(key) + (key.empty() && prefix_.empty() ? "" : ": ") + why);
  }
  std::string name(const std::string& key) const {
    if (prefix_.empty()) return key;
    return key.empty() ? prefix_ : prefix_ + "." + key;
  }
  bool has(const std::string& key) {
    used_.insert(key);
    return n_[key] && !n_[key].IsNull();
  }
  YAML::Node node(const std::string& key) {
    if (!has(key)) fail(key, "missing");
    return n_[key];
  }
  double number(const std::string& key) {
    const YAML::Node v = node(key);
    double x;
    if (!v.IsScalar() || !YAML::convert<double>::decode(v, x)) fail(key, "expected a number");
    if (!std::isfinite(x)) fail(key, "not finite");
    return x;
  }
  double number(const std::string& key, double def) { return has(key) ? number(key) : def; }
  /// An integer in [lo, hi] (default: the int range): a value outside is refused, never wrapped.
  long long integer(const std::string& key, long long def, long long lo = std::numeric_limits<int>::min(),
                    long long hi = std::numeric_limits<int>::max()) {
    if (!has(key)) return def;
    const YAML::Node v = n_[key];
    long long x;
    double d;
    if (!v.IsScalar() || !YAML::convert<double>::decode(v, d) || d != std::floor(d))
      fail(key, "expected an integer");
    // Written with an exponent or a point (1e3, 1000.0) it is the double's value, where the double
    // holds every integer up to 2^53 exactly; beyond that, and beyond long long, it is out of range.
    constexpr double kExactIntegers = 9007199254740992.0;  // 2^53
    const bool written_out = YAML::convert<long long>::decode(v, x);
    const bool exact_double = std::fabs(d) <= kExactIntegers;
    if (!written_out && exact_double) x = static_cast<long long>(d);
    if ((!written_out && !exact_double) || x < lo || x > hi)
      fail(key, "out of range (" + std::to_string(lo) + " to " + std::to_string(hi) + ")");
    return x;
  }
  bool boolean(const std::string& key, bool def) {
    if (!has(key)) return def;
    bool b;
    if (!n_[key].IsScalar() || !YAML::convert<bool>::decode(n_[key], b)) fail(key, "expected true or false");
    // yaml-cpp decodes the text of a quoted scalar too ('no' -> false); a quoted value is text.
    if (n_[key].Tag() == "!") fail(key, "expected true or false, not the quoted text '" + n_[key].as<std::string>() + "'");
    return b;
  }
  std::string text(const std::string& key) {
    const YAML::Node v = node(key);
    if (!v.IsScalar()) fail(key, "expected a string");
    return v.as<std::string>();
  }
  std::string text(const std::string& key, const std::string& def) { return has(key) ? text(key) : def; }
  /// One of `allowed`; an empty default makes the field required.
  std::string choice(const std::string& key, const std::string& def, const std::set<std::string>& allowed) {
    const std::string s = def.empty() ? text(key) : text(key, def);
    if (!allowed.count(s)) {
      std::string all;
      for (const auto& a : allowed) all += (all.empty() ? "" : ", ") + a;
      fail(key, "'" + s + "' is not one of " + all);
    }
    return s;
  }
  Eigen::VectorXd vector(const std::string& key, int size) {
    const YAML::Node v = node(key);
    if (!v.IsSequence() || static_cast<int>(v.size()) != size)
      fail(key, "expected a list of " + std::to_string(size) + " numbers");
    Eigen::VectorXd x(size);
    for (int i = 0; i < size; ++i) {
      if (!v[i].IsScalar() || !YAML::convert<double>::decode(v[i], x[i]))
        fail(key, "item " + std::to_string(i) + ": expected a number");
      if (!std::isfinite(x[i])) fail(key, "item " + std::to_string(i) + ": not finite");
    }
    return x;
  }
  /// A list of `size` numbers, each of which may be null (then `null_value`, a bound left open).
  Eigen::VectorXd vectorOrNulls(const std::string& key, int size, double null_value) {
    const YAML::Node v = node(key);
    if (!v.IsSequence() || static_cast<int>(v.size()) != size)
      fail(key, "expected a list of " + std::to_string(size) + " numbers or nulls");
    Eigen::VectorXd x(size);
    for (int i = 0; i < size; ++i) {
      const std::string item = "item " + std::to_string(i) + ": ";
      if (v[i].IsNull()) {
        x[i] = null_value;
        continue;
      }
      if (!v[i].IsScalar() || !YAML::convert<double>::decode(v[i], x[i])) fail(key, item + "expected a number or null");
      if (!std::isfinite(x[i])) fail(key, item + "not finite (null: no limit)");
    }
    return x;
  }
  /// A number (the same for every joint) or a list of `size` numbers.
  Eigen::VectorXd numberOrVector(const std::string& key, int size) {
    const YAML::Node v = node(key);
    if (v.IsScalar()) return Eigen::VectorXd::Constant(size, number(key));
    return vector(key, size);
  }
  Fields sub(const std::string& key) { return Fields(node(key), file_, name(key)); }
  /// A section that may be left out (then every field takes its default).
  Fields optionalSub(const std::string& key) {
    if (!has(key)) return Fields(YAML::Node(YAML::NodeType::Map), file_, name(key));
    return sub(key);
  }
  bool isText(const std::string& key) { return has(key) && n_[key].IsScalar() && !isNumber(n_[key]); }
  /// Whether the key is given, as null (`key:` or `key: null`), which has() counts as left out.
  bool isNull(const std::string& key) {
    used_.insert(key);
    return n_[key] && n_[key].IsNull();
  }
  const std::string& file() const { return file_; }

 private:
  static bool isNumber(const YAML::Node& v) {
    double d;
    return YAML::convert<double>::decode(v, d);
  }
  YAML::Node n_;
  std::string file_, prefix_;
  std::set<std::string> used_;
  bool finished_ = false;
};

BasePose<double> readPose(Fields f, nlohmann::json& echo) {
  const Eigen::VectorXd pos = f.has("position_m") ? f.vector("position_m", 3) : Eigen::VectorXd::Zero(3);
  const Eigen::VectorXd rpy = f.has("rpy_deg") ? f.vector("rpy_deg", 3) : Eigen::VectorXd::Zero(3);
  echo = {{"position_m", {pos[0], pos[1], pos[2]}}, {"rpy_deg", {rpy[0], rpy[1], rpy[2]}}};
  return basePoseFromRpyDeg(pos, rpy);
}

// An end-effector target: position_m required, rpy_deg required when the attitude is constrained.
// `has_attitude`: whether rpy_deg was given (without it the identity stands in, unused).
BasePose<double> readTarget(Fields f, bool need_attitude, bool* has_attitude) {
  const Eigen::VectorXd pos = f.vector("position_m", 3);
  if (need_attitude && !f.has("rpy_deg")) f.fail("rpy_deg", "missing (constrain: pose needs the target attitude)");
  *has_attitude = f.has("rpy_deg");
  const Eigen::VectorXd rpy = *has_attitude ? f.vector("rpy_deg", 3) : Eigen::VectorXd::Zero(3);
  return basePoseFromRpyDeg(pos, rpy);
}

std::vector<double> toStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }


// The refine's discretization by default (finer than the search's: the accuracy check raises it
// where the reference integration disagrees).
constexpr int kRefineSteps = 12, kRefineQuadraturePanels = 12;
// The search's penalty weights of a constrained end-effector target (per deg, per m).
constexpr double kEndEffectorAngleWeight = 100.0, kEndEffectorPositionWeight = 1000.0;

// A case file read section by section, in the order the sections depend on each other (the robot
// before the joint vectors, the formulation before the limits and the duration, the problem
// before what it carries). Each reader checks its section, fills the problem or the options and
// writes its echo from the values it kept, beside the reading.
class CaseParser {
 public:
  CaseParser(const YAML::Node& root, const std::string& path, const std::string& base_dir, const CaseOverrides& overrides)
      : path_(path), base_dir_(base_dir), overrides_(overrides), top_(root, path, "") {}

  PlanningCase parse() {
    readName();
    readRobot();
    readEndpoints();
    readFormulation();
    readLimits();
    readDuration();
    readBase();
    readEndEffectorTarget();
    readCost();
    readConstraints();
    readCollision();
    readIntegrator();
    readSearch();
    readRefine();
    return build();
  }

 private:
  void readName() {
    name_ = top_.text("name", std::filesystem::path(path_).stem().string());
    try {
      (void)nlohmann::json(name_).dump();
    } catch (const nlohmann::json::exception&) {
      top_.fail("name", "not valid UTF-8");
    }
    echo_["name"] = name_;
  }

  // The robot, relative to the case file; the end-effector section first: its frame decides how
  // the robot is loaded.
  void readRobot() {
    const std::string robot_rel = top_.text("robot");
    std::filesystem::path rp(robot_rel);
    if (rp.is_relative()) rp = std::filesystem::path(base_dir_) / rp;
    robot_path_ = overrides_.robot_path.empty() ? rp.lexically_normal().string() : overrides_.robot_path;
    eef_.emplace(top_.optionalSub("end_effector"));  // checks its keys when parsing ends, like top
    RobotLoadOptions load_options;
    // lock_joints: [name, ...], URDF joints held fixed at zero (rotors, fingers: urdf.hpp).
    if (top_.has("lock_joints")) {
      const YAML::Node list = top_.node("lock_joints");
      if (!list.IsSequence()) top_.fail("lock_joints", "expected a list of joint names");
      for (size_t i = 0; i < list.size(); ++i) {
        if (!list[i].IsScalar() || list[i].as<std::string>().empty())
          top_.fail("lock_joints", "item " + std::to_string(i) + ": expected a joint name");
        lock_joints_.push_back(list[i].as<std::string>());
      }
    }
    load_options.locked_joints = lock_joints_;
    if (top_.has("end_effector")) {
      ee_.emplace();
      if (eef_->has("frame")) {
        ee_->frame = eef_->text("frame");
        if (ee_->frame.empty()) eef_->fail("frame", "empty: name a link or fixed frame of the robot, or leave the key out for its tip");
      }
      load_options.end_effector = ee_->frame;
      const std::string k = eef_->choice("constrain", "pose", {"none", "position", "pose"});
      ee_->constrain = k == "none" ? EndEffectorTarget::Constrain::None
                       : k == "position" ? EndEffectorTarget::Constrain::Position
                                         : EndEffectorTarget::Constrain::Pose;
      const BasePose<double> pose =
          readTarget(eef_->sub("target"), ee_->constrain == EndEffectorTarget::Constrain::Pose, &ee_->has_attitude);
      ee_->target = basePlacement(pose);
      ee_->naive_baseline = eef_->boolean("naive_baseline", true);
      if (ee_->naive_baseline && ee_->constrain == EndEffectorTarget::Constrain::None && eef_->has("naive_baseline"))
        eef_->fail("naive_baseline", "true needs constrain: position or pose (the baseline is a plan to the target)");
    }
    free_end_ = ee_ && ee_->constrain != EndEffectorTarget::Constrain::None;
    try {
      LoadedRobot lr = overrides_.robot_urdf.empty()
                           ? loadRobotUrdfFile(robot_path_, load_options)
                           : loadRobotUrdfString(overrides_.robot_urdf, robot_path_, load_options);
      robot_ = std::make_shared<const RobotModel>(std::move(lr.model));
      robot_warnings_ = lr.warnings;
      collision_shapes_ = std::move(lr.collisions);
    } catch (const RobotLoadError& e) {
      const std::string what = e.what();
      const char* field = what.find("locked joint '") != std::string::npos ? "lock_joints"
                          : ee_ && !ee_->frame.empty()                    ? "end_effector.frame"
                                                                          : "robot";
      throw InputError(path_ + ": " + field + ": " + what);
    }
    if (ee_) ee_->frame = robot_->end_effector_frame;
    echo_["robot"] = robot_rel;
    echo_["lock_joints"] = nlohmann::json(lock_joints_);
    n_ = robot_->nq();
  }

  // The mode and the joint endpoints. With a constrained end-effector target q^f is optional: the
  // end is a decision, and qf_deg (or else the fixed-base inverse kinematics of the target) is its
  // initial guess.
  void readEndpoints() {
    mode_ = top_.choice("mode", "", {"fixed", "free"});
    echo_["mode"] = mode_;
    // gravity_m_s2: [gx, gy, gz] (inertial), the field a fixed base's arm hangs in, for the joint
    // torques (cost/dynamics.hpp); null by default (the paper's model: none).
    if (top_.has("gravity_m_s2")) {
      gravity_ = top_.vector("gravity_m_s2", 3);
      if (mode_ != "fixed" && !gravity_.isZero(0))
        top_.fail("gravity_m_s2", std::string("needs mode: fixed (") + kFreeBaseGravityReason + ")");
      echo_["gravity_m_s2"] = toStd(Eigen::VectorXd(gravity_));
    } else {
      echo_["gravity_m_s2"] = nullptr;
    }
    q0_ = top_.vector("q0_deg", n_) * kRadPerDeg;
    if (!free_end_ && !top_.has("qf_deg")) top_.fail("qf_deg", "missing (required unless end_effector constrains a target)");
    qf_given_ = top_.has("qf_deg");
    qf_ = qf_given_ ? Eigen::VectorXd(top_.vector("qf_deg", n_) * kRadPerDeg) : q0_;
    echo_["q0_deg"] = toStd(q0_ / kRadPerDeg);
    echo_["qf_deg"] = qf_given_ ? nlohmann::json(toStd(qf_ / kRadPerDeg)) : nlohmann::json(nullptr);
  }

  void readFormulation() {
    tr_.emplace(top_.optionalSub("trajectory"));
    Fields& tr = *tr_;
    form_ = tr.choice("formulation", "paper", {"paper", "general"});
    if (form_ == "general") {
      degree_ = static_cast<int>(tr.integer("degree", 8));
      if (degree_ <= 5 || degree_ > kMaxBezierDegree)
        tr.fail("degree", "the general formulation needs 5 < degree <= " + std::to_string(kMaxBezierDegree));
    } else if (tr.has("degree") && tr.integer("degree", 5) != 5) {
      tr.fail("degree", "the paper formulation is degree 5");
    }
    half_width_deg_ = tr.number("search_half_width_deg", kDefaultSearchHalfWidthDeg);
    if (!(half_width_deg_ > 0)) tr.fail("search_half_width_deg", "must be > 0");
    echo_["trajectory"] = {{"formulation", form_}, {"degree", degree_}, {"search_half_width_deg", half_width_deg_}};
    formulation_.emplace(makeFormulation(qf_));
  }

  BezierFormulation makeFormulation(const Eigen::VectorXd& end) const {
    return form_ == "paper" ? BezierFormulation::paper(q0_, end, free_end_)
                            : BezierFormulation::general(q0_, end, degree_, free_end_);
  }

  void readLimits() {
    limits_.q_min.resize(n_);
    limits_.q_max.resize(n_);
    for (int i = 0; i < n_; ++i) {
      limits_.q_min[i] = robot_->joints[i].lower;
      limits_.q_max[i] = robot_->joints[i].upper;
    }
    Fields lim = top_.sub("limits");
    // Left out or `robot`: the URDF's ranges. null, as torque_max_Nm's: no position limits, every
    // range open like a continuous joint's; a null in min or max opens that side of that joint.
    constexpr double kOpen = std::numeric_limits<double>::infinity();
    if (lim.isNull("q_deg")) {
      limits_.q_min.setConstant(-kOpen);
      limits_.q_max.setConstant(kOpen);
    } else if (lim.has("q_deg") && !lim.isText("q_deg")) {
      Fields q = lim.sub("q_deg");
      limits_.q_min = q.vectorOrNulls("min", n_, -kOpen) * kRadPerDeg;
      limits_.q_max = q.vectorOrNulls("max", n_, kOpen) * kRadPerDeg;
    } else if (lim.has("q_deg") && lim.text("q_deg") != "robot") {
      lim.fail("q_deg", "expected 'robot' or {min: [...], max: [...]}");
    }
    limits_.qdot_max = lim.isText("qdot_max_deg_s") ? urdfRatings(lim, "qdot_max_deg_s", "velocity")
                                                     : Eigen::VectorXd(lim.numberOrVector("qdot_max_deg_s", n_) * kRadPerDeg);
    limits_.qddot_max = lim.numberOrVector("qddot_max_deg_s2", n_) * kRadPerDeg;
    for (int i = 0; i < n_; ++i) {
      const std::string j = " (joint " + std::to_string(i + 1) + ")";
      if (!(limits_.q_min[i] < limits_.q_max[i])) lim.fail("q_deg", "min must be below max" + j);
      if (!(limits_.qdot_max[i] > 0)) lim.fail("qdot_max_deg_s", "must be > 0" + j);
      if (!(limits_.qddot_max[i] > 0)) lim.fail("qddot_max_deg_s2", "must be > 0" + j);
      // The values to 12 digits, which show what decides (a limit of 1.5 rad is 85.9436692696 deg).
      const auto outside = [&](double q) {
        char text[160];
        std::snprintf(text, sizeof text, "joint %d: %.12g deg outside the limits [%.12g, %.12g] deg", i + 1,
                      q * kDegPerRad, limits_.q_min[i] * kDegPerRad, limits_.q_max[i] * kDegPerRad);
        return std::string(text);
      };
      if (q0_[i] < limits_.q_min[i] || q0_[i] > limits_.q_max[i]) top_.fail("q0_deg", outside(q0_[i]));
      if (qf_given_ && (qf_[i] < limits_.q_min[i] || qf_[i] > limits_.q_max[i])) top_.fail("qf_deg", outside(qf_[i]));
    }
    // A continuous joint has no position limit, a joint may have no torque limit: null in the echo
    // (JSON has no infinity).
    const auto orNull = [](const Eigen::VectorXd& v, double unit) {  // v / unit
      nlohmann::json out = nlohmann::json::array();
      for (int i = 0; i < v.size(); ++i) out.push_back(std::isfinite(v[i]) ? nlohmann::json(v[i] / unit) : nlohmann::json(nullptr));
      return out;
    };
    echo_["limits"] = {{"q_min_deg", orNull(limits_.q_min, kRadPerDeg)}, {"q_max_deg", orNull(limits_.q_max, kRadPerDeg)},
                       {"qdot_max_deg_s", toStd(limits_.qdot_max / kRadPerDeg)},
                       {"qddot_max_deg_s2", toStd(limits_.qddot_max / kRadPerDeg)}};
    if (lim.has("torque_max_Nm")) {
      limits_.torque_max = readTorqueLimits(lim);
      echo_["limits"]["torque_max_Nm"] = orNull(limits_.torque_max, 1.0);
    }
  }

  // `robot` for limits.qdot_max_deg_s or torque_max_Nm: each joint's URDF <limit velocity>
  // (rad/s) or <limit effort> (N m), which must be given (> 0) for every joint.
  Eigen::VectorXd urdfRatings(Fields& lim, const char* field, const std::string& attribute) {
    if (lim.text(field) != "robot") lim.fail(field, "expected 'robot', a number or a list of " + std::to_string(n_));
    Eigen::VectorXd v(n_);
    for (int i = 0; i < n_; ++i) {
      const RevoluteJoint<double>& j = robot_->joints[i];
      v[i] = attribute == "velocity" ? j.velocity_limit : j.effort_limit;
      if (!(v[i] > 0))
        lim.fail(field, "robot: joint '" + j.name + "' (joint " + std::to_string(i + 1) + ") has no <limit " + attribute +
                            "> in the URDF (0 or none): give the limits as numbers");
    }
    return v;
  }

  // limits.torque_max_Nm: one number for every joint or a list of n, each > 0 (N m), null for a
  // joint without a limit.
  Eigen::VectorXd readTorqueLimits(Fields& lim) {
    if (lim.isText("torque_max_Nm")) return urdfRatings(lim, "torque_max_Nm", "effort");
    if (lim.node("torque_max_Nm").IsScalar()) {
      const double t = lim.number("torque_max_Nm");
      if (!(t > 0)) lim.fail("torque_max_Nm", "must be > 0");
      return Eigen::VectorXd::Constant(n_, t);
    }
    const Eigen::VectorXd t = lim.vectorOrNulls("torque_max_Nm", n_, std::numeric_limits<double>::infinity());
    for (int i = 0; i < n_; ++i)
      if (!(t[i] > 0)) lim.fail("torque_max_Nm", "item " + std::to_string(i) + ": must be > 0 (null: no limit)");
    return t;
  }

  // The maneuver time: a number, or eq20 (the shortest admissible time of the straight line,
  // Eq. 20). Then the search's problem, which the later sections fill.
  void readDuration() {
    double T;
    const bool eq20 = top_.isText("T_s");
    if (eq20) {
      if (top_.text("T_s") != "eq20") top_.fail("T_s", "expected a number of seconds or 'eq20'");
      if (!qf_given_) top_.fail("T_s", "eq20 needs qf_deg (the straight line's end)");
      const Eigen::VectorXd x = formulation_->straightLineDecision();
      T = minimumDuration(BezierTrajectory<double>(formulation_->controlPoints(x.data()), 1.0), limits_.qdot_max,
                          limits_.qddot_max);
    } else {
      T = top_.number("T_s");
      if (!(T > 0)) top_.fail("T_s", "must be > 0");
    }
    // One range for both. eq20 with q0 = qf gives 0, or a rounding-level time where a straight
    // line fitted to the degree moves by 1e-17 rad.
    if (!(T >= kMinManeuverTime && T <= kMaxManeuverTime)) {
      const std::string range = "[" + formatDouble(kMinManeuverTime) + ", " + formatDouble(kMaxManeuverTime) + "] s";
      top_.fail("T_s", eq20 ? "eq20 gives T = " + formatDouble(T) + " s, outside " + range +
                                  " (q0_deg and qf_deg equal, or nearly?): give T_s in seconds"
                            : "must be in " + range);
    }
    echo_["T_s"] = T;
    if (qf_given_) {
      int joint = 0;
      const double least = minimumRestToRestTime(q0_, qf_, limits_.qdot_max, limits_.qddot_max, &joint);
      if (T < least * (1 - 1e-12))
        case_warnings_.push_back(path_ + ": T_s: " + formatDouble(T) + " s is shorter than the " + formatDouble(least) +
                                 " s any motion from q0_deg to qf_deg within limits.qdot_max_deg_s and "
                                 "qddot_max_deg_s2 needs (joint '" + robot_->joints[joint].name + "', joint " +
                                 std::to_string(joint + 1) + ", at rest at both ends): the plan cannot respect the limits");
      else if (form_ == "paper" && !free_end_) {
        // The paper formulation's one motion to a given q^f is the quintic: Eq. 20 gives its least T.
        const Eigen::VectorXd x = formulation_->straightLineDecision();
        const double quintic = minimumDuration(BezierTrajectory<double>(formulation_->controlPoints(x.data()), 1.0),
                                               limits_.qdot_max, limits_.qddot_max);
        if (T < quintic * (1 - 1e-12))
          case_warnings_.push_back(path_ + ": T_s: " + formatDouble(T) + " s is shorter than the " + formatDouble(quintic) +
                                   " s (Eq. 20, T_s: eq20) the paper formulation's one motion to qf_deg, the quintic, "
                                   "needs within limits.qdot_max_deg_s and qddot_max_deg_s2: the plan cannot respect "
                                   "the limits (the general formulation's curves are not bound to the quintic; no "
                                   "motion is faster than " +
                                   formatDouble(least) + " s)");
      } else {
        // A T any motion could make can still be too short for every curve of this degree
        // (leastLimitScales certifies the general formulation with q^f given; none otherwise).
        for (const JointLimitScale& s : leastLimitScales(*formulation_, T, limits_)) {
          if (!s.unattainable()) continue;
          std::string peaks;
          if (s.peak_qdot > 0)
            peaks += formatDouble(s.peak_qdot * kDegPerRad) + " deg/s against " +
                     formatDouble(limits_.qdot_max[s.joint] * kDegPerRad);
          if (s.peak_qddot > 0)
            peaks += std::string(peaks.empty() ? "" : ", ") + formatDouble(s.peak_qddot * kDegPerRad) +
                     " deg/s^2 against " + formatDouble(limits_.qddot_max[s.joint] * kDegPerRad);
          case_warnings_.push_back(
              path_ + ": limits: joint '" + robot_->joints[s.joint].name + "' (joint " + std::to_string(s.joint + 1) +
              "): no curve of trajectory.degree " + std::to_string(formulation_->degree()) + " from q0_deg to qf_deg in T_s = " +
              formatDouble(T) + " s, at rest at both ends, keeps limits.qdot_max_deg_s and qddot_max_deg_s2: "
              "they would have to be " + formatDouble(s.lower) + " times higher at least (a linear program per joint, "
              "refine/limit_scale.hpp; its curve peaks at " + peaks +
              "): the plan cannot respect the limits; a longer T_s can, and a higher degree may (docs/refine.md)");
        }
      }
    }
    problem_ = std::make_unique<PlanningProblem>(robot_, *formulation_, T);
    problem_->mode = mode_ == "free" ? BaseMode::Free : BaseMode::Fixed;
    problem_->gravity = gravity_;
    problem_->limits = limits_;
    if (problem_->mode == BaseMode::Fixed && limits_.hasTorqueLimits() && gravity_.isZero(0))
      case_warnings_.push_back(path_ + ": limits.torque_max_Nm: mode fixed without gravity_m_s2: the torques leave out "
                               "the arm's weight, which the motors of an arm under a hovering UAV carry "
                               "(docs/dynamics.md)");
  }

  // Echoed as used, defaults too: the initial pose at the origin, level, and no desired pose when
  // the case gives none (summary.json's inputs.base always has its five fields).
  void readBase() {
    nlohmann::json be = {{"initial", {{"position_m", {0.0, 0.0, 0.0}}, {"rpy_deg", {0.0, 0.0, 0.0}}}},
                         {"desired", nullptr},
                         {"reference", "initial"},
                         {"constrain_attitude", false},
                         {"constrain_position", false}};
    echo_["base"] = be;
    if (!top_.has("base")) return;
    Fields b = top_.sub("base");
    if (b.has("initial")) problem_->base_initial = readPose(b.sub("initial"), be["initial"]);
    if (b.has("desired")) problem_->base_desired = readPose(b.sub("desired"), be["desired"]);
    problem_->base_reference = problem_->base_initial;
    if (b.has("reference")) {
      if (b.isText("reference")) {
        const std::string r = b.choice("reference", "initial", {"initial", "desired"});
        if (r == "desired") {
          if (!problem_->base_desired) b.fail("reference", "'desired' needs base.desired");
          problem_->base_reference = *problem_->base_desired;
        }
        be["reference"] = r;
      } else {
        problem_->base_reference = readPose(b.sub("reference"), be["reference"]);
      }
    }
    constrain_att_ = b.boolean("constrain_attitude", false);
    constrain_pos_ = b.boolean("constrain_position", false);
    if ((constrain_att_ || constrain_pos_) && !problem_->base_desired)
      b.fail("constrain_attitude", "constraints on the final base pose need base.desired");
    be["constrain_attitude"] = constrain_att_;
    be["constrain_position"] = constrain_pos_;
    echo_["base"] = be;
  }

  // The end-effector target: the naive baseline's fixed-base inverse kinematics, the free end's guess.
  void readEndEffectorTarget() {
    if (!ee_) return;
    // Beyond 3R (R once the base is held) from the base's start no motion reaches (reachBound);
    // such a target, up to 1e308 m, only sent the solvers to overflow.
    const double R = reachBound(*robot_), factor = problem_->mode == BaseMode::Free ? 3.0 : 1.0;
    const double distance = (ee_->target.t - problem_->base_initial.position).stableNorm();  // no overflow at 1e308
    if (!(distance <= factor * R)) {
      char why[240];
      std::snprintf(why, sizeof why,
                    "%.6g m from the base's initial position: beyond every motion's reach, %g R with R = %.6g m the "
                    "robot's reach bound", distance, factor, R);
      eef_->sub("target").fail("position_m", why);
    }
    const bool pose = ee_->has_attitude && ee_->constrain != EndEffectorTarget::Constrain::Position;
    ee_->naive_qf = fixedBaseInverseKinematics(*robot_, problem_->base_initial, ee_->target, pose, limits_, q0_,
                                               &ee_->naive_ik_residual);
    if (!qf_given_) {
      qf_ = ee_->naive_qf;
      problem_->formulation = makeFormulation(qf_);
    }
    problem_->ee_desired = ee_->target;
    const Vec3<double> rpy = rpyFromRotation<double>(ee_->target.R) * kDegPerRad;
    echo_["end_effector"] = {{"frame", ee_->frame},
                             {"target", {{"position_m", {ee_->target.t[0], ee_->target.t[1], ee_->target.t[2]}},
                                         {"rpy_deg", ee_->has_attitude ? nlohmann::json{rpy[0], rpy[1], rpy[2]} : nlohmann::json()}}},
                             {"constrain", constrainName(ee_->constrain)},
                             {"naive_baseline", ee_->naive_baseline && ee_->constrain != EndEffectorTarget::Constrain::None},
                             {"qf_guess", qf_given_ ? "qf_deg" : "fixed-base inverse kinematics"},
                             {"naive_qf_deg", toStd(ee_->naive_qf / kRadPerDeg)},
                             {"naive_ik_residual", ee_->naive_ik_residual}};
  }

  void readCost() {
    Fields co = top_.optionalSub("cost");
    PlanningProblem& p = *problem_;
    p.gamma1_weight = co.number("gamma1", 1.0);
    p.gamma2_weight = co.number("gamma2", 1.0);
    if (p.gamma1_weight < 0) co.fail("gamma1", "must be >= 0");
    if (p.gamma2_weight < 0) co.fail("gamma2", "must be >= 0");
    if (co.has("M1") && !(co.isText("M1") && co.text("M1") == "paper")) p.M1 = co.vector("M1", 6);
    if (co.has("M2") && !(co.isText("M2") && co.text("M2") == "paper")) p.M2 = co.vector("M2", n_);
    if ((p.M1.array() < 0).any()) co.fail("M1", "weights must be >= 0");
    if ((p.M2.array() < 0).any()) co.fail("M2", "weights must be >= 0");
    p.norm = normFromName(co.choice("norm", "paper", {"paper", "smooth", "squared"}));
    echo_["cost"] = {{"gamma1", p.gamma1_weight}, {"gamma2", p.gamma2_weight},
                     {"M1", toStd(p.M1)}, {"M2", toStd(p.M2)}, {"norm", normName(p.norm)}};
  }

  // The constraints in the search fitness.
  void readConstraints() {
    FitnessSettings& fs = options_.fitness;
    if (free_end_) {  // a constrained end-effector target: its miss is penalized unless the case says
      fs.w_ee_angle = ee_->constrain == EndEffectorTarget::Constrain::Pose ? kEndEffectorAngleWeight : 0.0;
      fs.w_ee_position = kEndEffectorPositionWeight;
    }
    if (top_.has("constraints")) {
      Fields k = top_.sub("constraints");
      order_.handling = k.choice("scheme", "penalty", {"penalty", "feasibility"}) == "penalty"
                            ? ConstraintHandling::Penalty
                            : ConstraintHandling::FeasibilityRules;
      fs.w_dq = k.number("w_dq", fs.w_dq);
      fs.w_base_angle = k.number("w_base_angle", fs.w_base_angle);
      fs.w_base_position = k.number("w_base_position", fs.w_base_position);
      fs.w_limits = k.number("w_limits", fs.w_limits);
      fs.w_ee_angle = k.number("w_ee_angle", fs.w_ee_angle);
      fs.w_ee_position = k.number("w_ee_position", fs.w_ee_position);
      fs.w_collision = k.number("w_collision", fs.w_collision);
      for (double w : {fs.w_dq, fs.w_base_angle, fs.w_base_position, fs.w_limits, fs.w_ee_angle, fs.w_ee_position,
                       fs.w_collision})
        if (w < 0) k.fail("", "weights must be >= 0");
      if (fs.w_ee_angle > 0 && !(ee_ && ee_->has_attitude))
        k.fail("w_ee_angle", ee_ ? "the end-effector target has no rpy_deg, so there is no attitude miss to weigh"
                                 : "the case has no end_effector target to weigh");
      if (fs.w_ee_position > 0 && !ee_) k.fail("w_ee_position", "the case has no end_effector target to weigh");
      if (k.has("collision")) collision_.emplace(k.sub("collision"));
    }
    echo_["constraints"] = {{"scheme", order_.handling == ConstraintHandling::Penalty ? "penalty" : "feasibility"},
                            {"w_dq_per_deg", fs.w_dq}, {"w_base_angle_per_deg", fs.w_base_angle},
                            {"w_base_position_per_m", fs.w_base_position}, {"w_limits", fs.w_limits},
                            {"w_ee_angle_per_deg", fs.w_ee_angle}, {"w_ee_position_per_m", fs.w_ee_position},
                            {"w_collision_per_m", fs.w_collision}};
  }

  // constraints.collision and obstacles (docs/collision.md): the pairs whose distance the plan
  // keeps at least margin_m, over the whole motion.
  void readCollision() {
    if (!collision_) {
      if (top_.has("obstacles")) top_.fail("obstacles", "obstacles need constraints.collision (its margin_m)");
      return;
    }
    Fields& c = *collision_;
    const double margin = c.number("margin_m", problem_->collision_margin);
    if (!(margin > 0) || margin > 1.0) c.fail("margin_m", "must be in (0, 1] m");
    std::vector<Obstacle> obstacles = readObstacles();
    std::unique_ptr<CollisionModel> model;
    try {
      model = std::make_unique<CollisionModel>(*robot_, collision_shapes_, obstacles);
    } catch (const std::invalid_argument& e) {
      // The loader's warning about a package:// mesh it could not resolve says why the file is
      // not there; the case's error is the first the user sees of it.
      const std::string what = e.what();
      std::string why;
      for (const std::string& w : robot_warnings_) {
        const std::string key = "mesh filename '";
        const size_t at = w.find(key), end = at == std::string::npos ? at : w.find('\'', at + key.size());
        if (end == std::string::npos || w.find("ROS_PACKAGE_PATH") == std::string::npos) continue;
        if (what.find("'" + w.substr(at + key.size(), end - at - key.size()) + "'") != std::string::npos) {
          why = " (" + w + ")";
          break;
        }
      }
      top_.fail("robot", "collision geometry: " + what + why);
    }
    nlohmann::json ignore_echo = nlohmann::json::array();
    const std::set<std::pair<int, int>> ignored_bodies = readIgnoredBodies(c, ignore_echo);
    // Self pairs that overlap at the start are the geometry's own overlaps (a shape reaching over
    // a joint, such as the stand-ins of links around a zero-length one): they are left out and
    // listed. A pair within the margin but apart at the start, an obstacle within it, or a self
    // pair within it at a fixed end makes every plan infeasible: refused, naming the pair.
    CollisionData data(*robot_, *model);
    computeDistances(*robot_, *model, data, q0_, basePlacement(problem_->base_initial));
    std::vector<bool> keep(model->pairs().size(), true);
    nlohmann::json at_start = nlohmann::json::array();
    for (size_t k = 0; k < keep.size(); ++k) {
      const CollisionPair& pr = model->pairs()[k];
      const double d = data.pairs[k].distance;
      if (!pr.obstacle && ignored_bodies.count({pr.body_a, pr.body_b})) {
        keep[k] = false;
      } else if (d < margin) {
        if (pr.obstacle || d >= 0)
          top_.fail("q0_deg", "the start puts " + pr.name + " at " + metres(d) +
                                  ", within constraints.collision.margin_m: lower the margin" +
                                  (pr.obstacle ? std::string(" or move the obstacle")
                                               : " or add the two bodies to constraints.collision.ignore"));
        keep[k] = false;
        at_start.push_back(pr.name);
      }
    }
    CollisionModel kept = model->restricted(keep);
    // Nothing to keep apart (a short arm whose bodies are all neighbours, say): the constraint
    // would check nothing, and its report would have no minimum to give.
    if (kept.pairs().empty()) {
      const size_t ignored = static_cast<size_t>(std::count(keep.begin(), keep.end(), false)) - at_start.size();
      top_.fail("constraints.collision",
                "no pair to keep apart: of the robot's " + std::to_string(model->pairs().size()) +
                    " pairs of non-adjacent bodies, " + std::to_string(ignored) + " ignored and " +
                    std::to_string(at_start.size()) + " overlapping at the start, and no obstacles; "
                    "remove constraints.collision, or add obstacles");
    }
    // At a fixed end the arm's shape at T is given, and with the base held (mode fixed) so is its
    // place: an obstacle within the margin there is as certain as one at the start. A free base
    // ends where the motion takes it, so its obstacle pairs at T are left to the plan.
    if (!free_end_) {
      CollisionData end(*robot_, kept);
      computeDistances(*robot_, kept, end, qf_, basePlacement(problem_->base_initial));
      const bool base_held = problem_->mode == BaseMode::Fixed;
      for (size_t k = 0; k < kept.pairs().size(); ++k) {
        const CollisionPair& pr = kept.pairs()[k];
        if (end.pairs[k].distance >= margin || (pr.obstacle && !base_held)) continue;
        top_.fail("qf_deg", "the end puts " + pr.name + " at " + metres(end.pairs[k].distance) +
                                ", within constraints.collision.margin_m" +
                                (pr.obstacle ? std::string(", with the base held (mode fixed): lower the margin or "
                                                           "move the obstacle")
                                             : " (and not at the start: add the bodies to "
                                               "constraints.collision.ignore if they may touch)"));
      }
    }
    nlohmann::json pair_names = nlohmann::json::array();
    for (const auto& pr : kept.pairs()) pair_names.push_back(pr.name);
    problem_->collision = std::make_shared<const CollisionModel>(std::move(kept));
    problem_->collision_margin = margin;
    echo_["constraints"]["collision"] = {{"margin_m", margin}, {"ignore", ignore_echo},
                                         {"overlapping_at_start", at_start}, {"pairs", pair_names}};
    collision_->finish();
  }

  // constraints.collision.ignore: [[link, link], ...], body pairs (a body named by its URDF link),
  // each as (lower, higher) body index; `echo` gets them as written.
  std::set<std::pair<int, int>> readIgnoredBodies(Fields& c, nlohmann::json& echo) const {
    std::set<std::pair<int, int>> out;
    if (!c.has("ignore")) return out;
    const YAML::Node list = c.node("ignore");
    if (!list.IsSequence()) c.fail("ignore", "expected a list of [link, link] pairs");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where = "item " + std::to_string(i);
      if (!list[i].IsSequence() || list[i].size() != 2 || !list[i][0].IsScalar() || !list[i][1].IsScalar())
        c.fail("ignore", where + ": expected [link, link]");
      const int a = bodyIndex(c, list[i][0].as<std::string>(), where), b = bodyIndex(c, list[i][1].as<std::string>(), where);
      out.insert({std::min(a, b), std::max(a, b)});
      echo.push_back({list[i][0].as<std::string>(), list[i][1].as<std::string>()});
    }
    return out;
  }

  static std::string metres(double d) {
    char text[64];
    std::snprintf(text, sizeof text, "%.6g m", d);
    return text;
  }

  // A body by its URDF link name (the base link or a moving link).
  int bodyIndex(Fields& f, const std::string& name, const std::string& where) const {
    if (name == robot_->base_link) return 0;
    std::string all = robot_->base_link;
    for (int i = 0; i < n_; ++i) {
      if (robot_->joints[i].child_link == name) return i + 1;
      all += ", " + robot_->joints[i].child_link;
    }
    f.fail("ignore", where + ": '" + name + "' is not a body of the robot (" + all + ")");
  }

  // obstacles: [{name, box: {size_m, position_m, rpy_deg}}, {sphere: {radius_m, position_m}},
  // {cylinder: {radius_m, length_m, position_m, rpy_deg}}], inertial frame.
  std::vector<Obstacle> readObstacles() {
    std::vector<Obstacle> out;
    nlohmann::json echo = nlohmann::json::array();
    if (!top_.has("obstacles")) {
      echo_["obstacles"] = echo;
      return out;
    }
    const YAML::Node list = top_.node("obstacles");
    if (!list.IsSequence()) top_.fail("obstacles", "expected a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where = "obstacles[" + std::to_string(i) + "]";
      if (!list[i].IsMap()) top_.fail("obstacles", "item " + std::to_string(i) + ": expected a mapping");
      Fields f(list[i], path_, where);
      Obstacle o;
      o.name = f.text("name", "obstacle " + std::to_string(i + 1));
      o.shape.body = -1;
      const int kinds = f.has("box") + f.has("sphere") + f.has("cylinder");
      if (kinds != 1) f.fail("", "give exactly one of box, sphere, cylinder");
      const std::string kind = f.has("box") ? "box" : f.has("sphere") ? "sphere" : "cylinder";
      Fields g = f.sub(kind);
      const auto size = [&](const std::string& key) {
        const double v = g.number(key);
        if (!(v >= kMinShapeSize && v <= kMaxShapeSize)) g.fail(key, "must be in [1e-6, 1e4] m");
        return v;
      };
      nlohmann::json e = {{"name", o.name}};
      if (kind == "box") {
        o.shape.kind = BodyShape::Kind::Box;
        const Eigen::VectorXd edges = g.vector("size_m", 3);
        for (int k = 0; k < 3; ++k)
          if (!(edges[k] >= kMinShapeSize && edges[k] <= kMaxShapeSize)) g.fail("size_m", "every edge must be in [1e-6, 1e4] m");
        o.shape.size = edges;
        e["box"] = {{"size_m", toStd(edges)}};
      } else if (kind == "sphere") {
        o.shape.kind = BodyShape::Kind::Sphere;
        o.shape.radius = size("radius_m");
        e["sphere"] = {{"radius_m", o.shape.radius}};
      } else {
        o.shape.kind = BodyShape::Kind::Cylinder;
        o.shape.radius = size("radius_m");
        o.shape.length = size("length_m");
        e["cylinder"] = {{"radius_m", o.shape.radius}, {"length_m", o.shape.length}};
      }
      const Eigen::VectorXd position = g.vector("position_m", 3);
      if (position.cwiseAbs().maxCoeff() > kMaxShapeSize) g.fail("position_m", "beyond 1e4 m");
      const Eigen::VectorXd rpy = kind != "sphere" && g.has("rpy_deg") ? g.vector("rpy_deg", 3) : Eigen::VectorXd::Zero(3);
      o.shape.placement = basePlacement(basePoseFromRpyDeg(position, rpy));
      e[kind]["position_m"] = toStd(position);
      if (kind != "sphere") e[kind]["rpy_deg"] = toStd(rpy);
      g.finish();
      f.finish();
      echo.push_back(e);
      out.push_back(std::move(o));
    }
    echo_["obstacles"] = echo;
    return out;
  }

  // The integrator and quadrature of the search problem. Defaults: PlanningProblem's own (the
  // planner's discretization) and IntegratorSettings'.
  void readIntegrator() {
    Fields in = top_.optionalSub("integrator");
    IntegratorSettings& is = problem_->integrator;
    QuadratureSettings& quad = problem_->quadrature;
    const std::vector<std::string> names = integratorNames();
    is.kind = integratorFromName(in.choice("method", integratorName(is.kind), {names.begin(), names.end()}));
    is.steps = static_cast<int>(in.integer("steps", is.steps, 1, kMaxSteps));
    is.rtol = in.number("rtol", is.rtol);
    is.atol = in.number("atol", is.atol);
    quad.panels = static_cast<int>(in.integer("quadrature_panels", quad.panels, 1, kMaxPanels));
    quad.points = static_cast<int>(in.integer("quadrature_points", quad.points));
    std::string why;
    if (!is.IsValid(&why)) throw InputError(path_ + ": " + why);
    if (quad.panels < 1) in.fail("quadrature_panels", "must be >= 1");
    if (quad.points < 1 || quad.points > 5) in.fail("quadrature_points", "must be 1..5");
    echo_["integrator"] = {{"method", integratorName(is.kind)}, {"steps", is.steps}, {"rtol", is.rtol},
                           {"atol", is.atol}, {"quadrature_panels", quad.panels}, {"quadrature_points", quad.points}};
  }

  // The search's algorithm: the case's, or the --algorithm override (refused by the registry,
  // naming its names, as the case's field is).
  const SearchAlgorithmEntry& searchAlgorithmEntry(Fields& s) const {
    const auto& names = searchAlgorithmNames();
    const std::string algo = s.choice("algorithm", "hpso", std::set<std::string>(names.begin(), names.end()));
    if (!overrides_.algorithm) return searchAlgorithm(algo);
    try {
      return searchAlgorithm(*overrides_.algorithm);
    } catch (const std::invalid_argument& e) {
      throw InputError(std::string("--algorithm: ") + e.what());
    }
  }

  // The algorithm's own settings (the registry's, search.hpp): a key of another algorithm is
  // refused naming the one it belongs to.
  AlgorithmSettings readAlgorithmSettings(Fields& s, const SearchAlgorithmEntry& algo) {
    for (const auto& other : searchAlgorithms())
      if (other.name != algo.name)
        for (const auto& k : other.settings) {
          const bool own = std::any_of(algo.settings.begin(), algo.settings.end(), [&](const AlgorithmSetting& a) { return a.key == k.key; });
          if (!own && s.has(k.key)) s.fail(k.key, "applies to algorithm " + other.name + " only");
        }
    AlgorithmSettings out;
    for (const auto& k : algo.settings)
      out[k.key] = k.boolean ? (s.boolean(k.key, k.default_value != 0) ? 1.0 : 0.0) : s.number(k.key, k.default_value);
    return out;
  }

  // The options every algorithm shares (SearchCommon).
  void readSearchCommon(Fields& s, SearchCommon& cm) {
    cm.k_max = static_cast<int>(s.integer("k_max", cm.k_max));
    has_epsilon_ = s.has("epsilon");
    cm.epsilon = s.number("epsilon", cm.epsilon);  // default: none (-inf, never stops on the value)
    cm.stall_tolerance = s.number("stall_tolerance", cm.stall_tolerance);
    cm.seed = static_cast<std::uint64_t>(s.integer("seed", static_cast<long long>(cm.seed), 0, std::numeric_limits<long long>::max()));
    cm.threads = static_cast<int>(s.integer("threads", cm.threads));
    if (overrides_.seed) cm.seed = *overrides_.seed;
    if (overrides_.threads) cm.threads = *overrides_.threads;
    cm.top_k = static_cast<int>(s.integer("top_k", cm.top_k));
    cm.order = order_;
  }

  // The search. Defaults: HpsoOptions' and SearchCommon's own.
  void readSearch() {
    Fields s = top_.optionalSub("search");
    const SearchAlgorithmEntry& algo = searchAlgorithmEntry(s);
    // Population and iterations: HpsoOptions' defaults for every algorithm. The general
    // formulation's search is a screening of the initial swarm (one iteration): its refine's
    // multi-start finds the optimum, and longer searches did not lower it on any example
    // (docs/case-files.md gives the measurement). The paper formulation keeps HPSO as published.
    const HpsoOptions defaults;
    const int default_iterations = problem_->formulation.kind() == BezierFormulation::Kind::General
                                       ? kGeneralFormulationSearchIterations
                                       : defaults.iterations;
    const int particles = static_cast<int>(s.integer("particles", defaults.particles, 1, kMaxParticles));
    const int iterations = static_cast<int>(s.integer("iterations", default_iterations, 1, kMaxIterations));
    // The work cap (kMaxWorkUnits): evaluations times the integration segments of each.
    const double segments = problem_->integrator.steps + problem_->quadrature.panels * problem_->quadrature.points;
    const std::string over = overWorkCap("particles x (iterations + 1) x (integrator.steps + quadrature nodes)",
                                         static_cast<double>(particles) * (iterations + 1.0) * segments);
    if (!over.empty()) s.fail("", over);
    const AlgorithmSettings own = readAlgorithmSettings(s, algo);
    SearchCommon cm;
    readSearchCommon(s, cm);
    common_ = cm;
    try {
      options_.search = algo.make(cm, particles, iterations, own);
    } catch (const std::invalid_argument& e) {
      throw InputError(path_ + ": " + e.what());
    }
    options_.search_half_width = half_width_deg_ * kRadPerDeg;
    // The echo: what was used, the shared settings and this algorithm's own (the registry's keys).
    nlohmann::json echo = {{"algorithm", algo.name}, {"particles", particles}, {"iterations", iterations},
                           {"k_max", cm.k_max}, {"epsilon", has_epsilon_ ? nlohmann::json(cm.epsilon) : nlohmann::json(nullptr)},
                           {"stall_tolerance", cm.stall_tolerance}, {"seed", cm.seed}, {"threads", cm.threads}};
    for (const auto& k : algo.settings)
      echo[k.key] = k.boolean ? nlohmann::json(own.at(k.key) != 0) : nlohmann::json(own.at(k.key));
    echo_["search"] = echo;
  }

  // The refine's work cap (kMaxWorkUnits), after its ranges: a field out of its range is named as such.
  void checkRefineWorkCap(Fields& f, const RefineOptions& r) const {
    // The accuracy check continues one start at 2, 4, ... 2^rounds times the segments.
    const double starts = r.candidates + (r.straight_line ? 1.0 : 0.0) + r.late_starts + r.random_starts +
                          (free_end_ ? r.reach_starts : 0) +
                          static_cast<double>(r.given_starts.size()) +
                          (r.accuracy_check ? std::ldexp(1.0, r.accuracy_rounds + 1) - 2 : 0.0);
    // A limit row costs about half a segment per evaluation (its window maximum and its share of
    // SLSQP's QP: 1 us per row at 42 variables, measured with limit_windows 6, 100 and 500 on
    // case2-general), so the windows count too (limit_windows: 1000 ran for minutes unnoticed).
    const double rows = 2.0 * limitWindowCount(r, refine_problem_->formulation) * 3.0 * n_;
    const double segments = refine_problem_->integrator.steps +
                            refine_problem_->quadrature.panels * refine_problem_->quadrature.points + 0.5 * rows;
    const std::string over = overWorkCap(
        "(starts + 2^(accuracy_rounds + 1) - 2) x max_evaluations x (1 + exchange_rounds) x (steps + quadrature nodes + "
        "limit rows / 2)",
        r.enabled ? starts * r.max_evaluations * (1.0 + r.exchange_rounds) * segments : 0.0);
    if (!over.empty()) f.fail("", over);
  }

  void readRefine() {
    refine_problem_ = std::make_unique<PlanningProblem>(*problem_);
    // Refine differentiates through the templated fixed-step path: the case's method if it is one,
    // else Magnus6 (a CVODE search), the planner's default, whose exact tangent gradients and sixth
    // order the accuracy check relies on (RK4, before, took the Jets over x and a doubling of the
    // steps bought 16x, not 64x: a re-orientation on a 2 kg hexacopter was still 3.4e-10 rad off
    // after four doublings).
    refine_problem_->integrator.kind =
        isFixedStep(problem_->integrator.kind) ? problem_->integrator.kind : IntegratorKind::Magnus6;
    RefineOptions& r = options_.refine;
    Fields f = top_.optionalSub("refine");
    r.enabled = f.boolean("enabled", r.enabled);
    r.objective = objectiveFromName(f.choice("objective", objectiveName(r.objective), {"cost", "peak_attitude"}));
    r.variables = variablesFromName(f.choice("variables", variablesName(r.variables), {"control_points", "smooth"}));
    r.candidates = static_cast<int>(f.integer("candidates", r.candidates));
    r.straight_line = f.boolean("straight_line", r.straight_line);
    r.late_starts = static_cast<int>(f.integer("late_starts", r.late_starts));
    r.random_starts = static_cast<int>(f.integer("random_starts", r.random_starts));
    r.random_start_scale = f.number("random_start_scale_deg", r.random_start_scale * kDegPerRad) / kDegPerRad;
    r.reach_starts = static_cast<int>(f.integer("reach_starts", r.reach_starts));
    r.reach_start_scale = f.number("reach_start_scale_deg", r.reach_start_scale * kDegPerRad) / kDegPerRad;
    r.max_evaluations = static_cast<int>(f.integer("max_evaluations", r.max_evaluations));
    r.exchange_rounds = static_cast<int>(f.integer("exchange_rounds", r.exchange_rounds));
    r.least_excess = f.boolean("least_excess", r.least_excess);
    r.limit_windows = static_cast<int>(f.integer("limit_windows", r.limit_windows));  // range: IsValid
    r.constraint_tolerance = f.number("constraint_tolerance", r.constraint_tolerance);
    r.accuracy_check = f.boolean("accuracy_check", r.accuracy_check);
    r.accuracy_tolerance = f.number("accuracy_tolerance", r.accuracy_tolerance);
    r.accuracy_gamma_rtol = f.number("accuracy_gamma_rtol", r.accuracy_gamma_rtol);
    r.accuracy_rounds = static_cast<int>(f.integer("accuracy_rounds", r.accuracy_rounds));  // range: IsValid
    const nlohmann::json starts_echo = readGivenStarts(f, r);
    r.seed = common_.seed;
    r.threads = static_cast<int>(f.integer("threads", common_.threads));
    if (overrides_.threads) r.threads = *overrides_.threads;
    refine_problem_->integrator.steps = static_cast<int>(f.integer("steps", kRefineSteps, 1, kMaxSteps));
    refine_problem_->quadrature.panels = static_cast<int>(f.integer("quadrature_panels", kRefineQuadraturePanels, 1, kMaxPanels));
    r.constrain_base_attitude = constrain_att_;
    r.constrain_base_position = constrain_pos_;
    r.constrain_end_effector_position = free_end_;
    r.constrain_end_effector_attitude = free_end_ && ee_->constrain == EndEffectorTarget::Constrain::Pose;
    std::string why;
    if (!r.IsValid(&why) || !variablesSuit(r, problem_->formulation, &why)) throw InputError(path_ + ": " + why);
    checkRefineWorkCap(f, r);
    echo_["refine"] = {{"enabled", r.enabled}, {"objective", objectiveName(r.objective)},
                       {"variables", variablesName(r.variables)}, {"candidates", r.candidates},
                       {"straight_line", r.straight_line}, {"late_starts", r.late_starts},
                       {"random_starts", r.random_starts}, {"random_start_scale_deg", r.random_start_scale * kDegPerRad},
                       {"reach_starts", r.reach_starts}, {"reach_start_scale_deg", r.reach_start_scale * kDegPerRad},
                       {"max_evaluations", r.max_evaluations}, {"exchange_rounds", r.exchange_rounds},
                       {"least_excess", r.least_excess}, {"limit_windows", r.limit_windows},
                       {"constraint_tolerance", r.constraint_tolerance}, {"accuracy_check", r.accuracy_check},
                       {"accuracy_tolerance", r.accuracy_tolerance}, {"accuracy_gamma_rtol", r.accuracy_gamma_rtol},
                       {"accuracy_rounds", r.accuracy_rounds}, {"threads", r.threads},
                       {"steps", refine_problem_->integrator.steps},
                       {"quadrature_panels", refine_problem_->quadrature.panels}};
    if (f.has("starts")) echo_["refine"]["starts"] = starts_echo;
  }

  // refine.starts: [TRAJ.json, ...], trajectory files (an earlier plan's trajectory.json, another
  // planner's) refined as starts beside the others, each of the case's formulation: its joints,
  // degree and T, and the points the formulation pins (q0, and q^f with a fixed end) exactly.
  nlohmann::json readGivenStarts(Fields& f, RefineOptions& r) {
    nlohmann::json echo = nlohmann::json::array();
    if (!f.has("starts")) return echo;
    const YAML::Node list = f.node("starts");
    if (!list.IsSequence()) f.fail("starts", "expected a list of trajectory files (TRAJ.json, docs/file-formats.md)");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string item = "item " + std::to_string(i) + ": ";
      if (!list[i].IsScalar() || list[i].as<std::string>().empty()) f.fail("starts", item + "expected a trajectory file");
      const std::string given = list[i].as<std::string>();
      std::filesystem::path tp(given);
      if (tp.is_relative()) tp = std::filesystem::path(base_dir_) / tp;
      const std::string path = tp.lexically_normal().string();
      Eigen::VectorXd x;
      try {
        x = caseDecisionOf(readTrajectoryFile(path, n_).trajectory, refine_problem_->formulation, refine_problem_->T, path);
      } catch (const InputError& e) {
        f.fail("starts", item + e.what());
      }
      r.given_starts.push_back({"given " + given, x});
      echo.push_back(given);
    }
    return echo;
  }

  PlanningCase build() {
    try {
      problem_->validate();
      refine_problem_->validate();
    } catch (const std::invalid_argument& e) {
      throw InputError(path_ + ": " + e.what());
    }
    warnTorqueLimitsAtRest();
    warnBasePositionOutOfReach();
    warnMoreEqualitiesThanDecisions();
    warnObjectiveZeroForEveryMotion();
    tr_->finish();
    eef_->finish();
    top_.finish();
    return PlanningCase{path_, name_, robot_path_, lock_joints_, robot_, robot_warnings_, case_warnings_, std::move(*problem_),
                        std::move(*refine_problem_), std::move(options_), std::move(echo_), std::move(ee_)};
  }

  // The motion starts (and, with a fixed end, ends) at rest at q0 (q^f), where the torques are the
  // weight's alone (zero without gravity): a limit below them there is one no motion can respect.
  // The paper formulation's one motion to a given q^f, the quintic, has its torque peaks too: a
  // limit below one of them (and above the torques at rest, warned of already) is one the plan
  // cannot respect, although a motion of the general formulation may.
  void warnTorqueLimitsAtRest() {
    const PlanningProblem& p = *refine_problem_;
    if (!p.limits.hasTorqueLimits()) return;
    const VecX<double> rest = VecX<double>::Zero(n_);
    std::vector<bool> warned(n_, false);
    for (const bool end : {false, true}) {
      if (end && free_end_) continue;
      const VecX<double> tau = jointTorques(*robot_, end ? qf_ : q0_, rest, rest, p.mode, p.gravityInBase()).tau;
      for (int i = 0; i < n_; ++i)
        if (std::abs(tau[i]) > p.limits.torque_max[i]) {
          warned[i] = true;
          char numbers[96];
          std::snprintf(numbers, sizeof numbers, "%.6g N m at rest at %s", std::abs(tau[i]), end ? "qf_deg" : "q0_deg");
          char limit[48];
          std::snprintf(limit, sizeof limit, "%.6g", p.limits.torque_max[i]);
          case_warnings_.push_back(path_ + ": limits.torque_max_Nm: joint '" + robot_->joints[i].name + "' (joint " +
                                   std::to_string(i + 1) + ") needs " + numbers +
                                   " (the arm's weight, gravity_m_s2), above its limit " + limit +
                                   ": no motion can respect it");
        }
    }
    if (p.formulation.kind() != BezierFormulation::Kind::Paper || free_end_) return;
    const BezierTrajectory<double> quintic(p.formulation.controlPoints(p.formulation.straightLineDecision().data()), p.T);
    const std::vector<TorquePeak> peaks = torquePeaks(*robot_, quintic, p.mode, p.gravityInBase());
    for (int i = 0; i < n_; ++i)
      if (!warned[i] && peaks[i].peak_abs > p.limits.torque_max[i] * (1 + 1e-12)) {
        char numbers[128];
        std::snprintf(numbers, sizeof numbers, "peaks at %.6g N m (t = %.6g s), above its limit %.6g",
                      peaks[i].peak_abs, peaks[i].time, p.limits.torque_max[i]);
        case_warnings_.push_back(path_ + ": limits.torque_max_Nm: joint '" + robot_->joints[i].name + "' (joint " +
                                 std::to_string(i + 1) + "): the paper formulation's one motion to qf_deg, the quintic, " +
                                 numbers + ": the plan cannot respect it (the general formulation's curves are not " +
                                 "bound to the quintic)");
      }
  }

  // The refine meets its equalities at T (the end-effector target, the final base pose) by moving
  // the decision values: with fewer of them than equalities (a pose target in the paper
  // formulation, whose decision is q(T) alone, on an arm of fewer than six joints; a low degree on
  // a short arm) h = 0 is generically out of reach, and the plan is the closest approach (the
  // refine solves it so: SLSQP takes no more equalities than variables).
  void warnMoreEqualitiesThanDecisions() {
    const PlanningProblem& p = *refine_problem_;
    if (p.formulation.kind() == BezierFormulation::Kind::Paper && !free_end_) return;  // q^f fixes the curve
    const int equalities = refineConstraintCount(p, options_.refine);
    const int decisions = p.decisionSize();
    if (equalities <= decisions) return;
    std::string what;
    if (ee_ && ee_->constrain != EndEffectorTarget::Constrain::None)
      what += std::string(ee_->constrain == EndEffectorTarget::Constrain::Pose ? "6" : "3") + " of the end-effector " +
              constrainName(ee_->constrain);
    if (constrain_att_) what += std::string(what.empty() ? "" : ", ") + "3 of the final base attitude";
    if (constrain_pos_) what += std::string(what.empty() ? "" : ", ") + "3 of the final base position";
    const bool paper = p.formulation.kind() == BezierFormulation::Kind::Paper;
    case_warnings_.push_back(
        path_ + ": trajectory." + (paper ? "formulation" : "degree") + ": " + std::to_string(equalities) +
        " equalities at T (" + what + ") and " + std::to_string(decisions) + " decision values (" +
        (paper ? "q(T) in the paper formulation" : "the control points of degree " + std::to_string(p.formulation.degree())) +
        "): only a target those values reach (one the arm's own motion made) is met, else the plan is the closest "
        "approach; " +
        (paper ? "the general formulation decides the path too" : "a higher degree decides more of the path"));
  }

  // A fixed base does not move: Gamma_1 (and the peak attitude) are 0 for every motion, so without
  // Gamma_2 the refine's objective is 0 wherever it looks, and the plan is any motion within the
  // limits (meeting the target, if any), not a chosen one.
  void warnObjectiveZeroForEveryMotion() {
    const PlanningProblem& p = *refine_problem_;
    if (p.mode != BaseMode::Fixed) return;
    const bool peak = options_.refine.objective == RefineOptions::Objective::PeakAttitude;
    if (!peak && p.gamma2_weight != 0) return;
    case_warnings_.push_back(path_ + ": " + (peak ? "refine.objective: peak_attitude" : "cost.gamma2: 0") +
                             " with mode fixed: the base does not move, so the objective is 0 for every "
                             "motion, and the plan is any motion within the limits, not a chosen one");
  }

  // A free base keeps the system CoM r_g still, so with q^f given its final position is
  // p(T) = r_g - R(T) rho_g(q^f) (docs/model.md): on the sphere of radius |rho_g(q^f)| about r_g,
  // and, with the final attitude constrained too, at one point. A desired position off that set is
  // one no motion reaches; the plan would only end in its closest approach.
  void warnBasePositionOutOfReach() {
    const PlanningProblem& p = *refine_problem_;
    if (p.mode != BaseMode::Free || !constrain_pos_ || free_end_ || !p.base_desired) return;
    const auto comInBase = [&](const VecX<double>& q) {
      KinematicsData data(*robot_);
      forwardKinematics(*robot_, data, q);
      computeMomentumMatrices(*robot_, data);
      return Vec3<double>(data.system_com);
    };
    const BasePose<double>& start = p.base_initial;
    const Vec3<double> rg = start.position + start.attitude.normalized().toRotationMatrix() * comInBase(q0_);
    const Vec3<double> rho_f = comInBase(qf_);
    const Vec3<double> desired = p.base_desired->position;
    char numbers[192];  // the numbers alone: the path, of any length, is joined as a string
    std::string what;
    if (constrain_att_) {
      const Vec3<double> at = rg - p.base_desired->attitude.normalized().toRotationMatrix() * rho_f;
      const double off = (desired - at).norm();
      if (!(off > options_.refine.accuracy_tolerance)) return;
      std::snprintf(numbers, sizeof numbers, "[%.6g, %.6g, %.6g] m (the system CoM stays put: docs/model.md), %.3g m",
                    at.x(), at.y(), at.z(), off);
      what = "with q^f given and the final attitude constrained, a free base ends at " + std::string(numbers);
    } else {
      const double off = std::abs((desired - rg).norm() - rho_f.norm());
      if (!(off > options_.refine.accuracy_tolerance)) return;
      std::snprintf(numbers, sizeof numbers,
                    "%.6g m about the system CoM [%.6g, %.6g, %.6g] m (which stays put: docs/model.md), %.3g m",
                    rho_f.norm(), rg.x(), rg.y(), rg.z(), off);
      what = "with q^f given, a free base ends on the sphere of radius " + std::string(numbers);
    }
    case_warnings_.push_back(path_ + ": base.desired.position_m: " + what + " from it: no motion reaches it");
  }

  const std::string& path_;
  const std::string& base_dir_;
  const CaseOverrides& overrides_;
  Fields top_;
  std::optional<Fields> eef_, tr_;  // sections that live to the end (finished before the result is built)
  std::optional<Fields> collision_;  // constraints.collision, read after the base
  std::vector<BodyShape> collision_shapes_;
  std::string name_, robot_path_, mode_, form_ = "paper";
  std::shared_ptr<const RobotModel> robot_;
  std::vector<std::string> robot_warnings_, lock_joints_, case_warnings_;
  std::optional<EndEffectorTarget> ee_;
  bool free_end_ = false, qf_given_ = false, constrain_att_ = false, constrain_pos_ = false, has_epsilon_ = false;
  int n_ = 0, degree_ = 5;
  double half_width_deg_ = kDefaultSearchHalfWidthDeg;
  Eigen::VectorXd q0_, qf_;
  std::optional<BezierFormulation> formulation_;
  JointLimits limits_;
  Vec3<double> gravity_ = Vec3<double>::Zero();  // gravity_m_s2 (inertial)
  std::unique_ptr<PlanningProblem> problem_, refine_problem_;
  ScoreOrder order_;  // how the search ranks (objective, violation)
  SearchCommon common_;
  PlanOptions options_;
  nlohmann::json echo_;  // every input as used (defaults filled in), for the report
};

PlanningCase parseCase(const YAML::Node& root, const std::string& path, const std::string& base_dir,
                       const CaseOverrides& overrides) {
  if (!root.IsMap()) throw InputError(path + ": expected a YAML mapping at the top level");
  return CaseParser(root, path, base_dir, overrides).parse();
}

}  // namespace

PlanningCase parsePlanningCase(const std::string& yaml, const std::string& source_name, const std::string& base_dir,
                               const CaseOverrides& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw InputError(source_name + ": not valid YAML: " + e.what());
  }
  return parseCase(root, source_name, base_dir, overrides);
}

PlanningCase loadPlanningCase(const std::string& path, const CaseOverrides& overrides) {
  return parsePlanningCase(readTextFile(path), path, std::filesystem::path(path).parent_path().string(), overrides);
}

}  // namespace aerom
