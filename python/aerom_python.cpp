// Python bindings (pybind11): a thin skin over the same library calls as the `aerom` program.
// numpy arrays in, numpy arrays out; SI units and radians inside, degrees only where a name says
// so (`rpy_deg`), as everywhere in aerom. Every array argument is size-checked (ValueError).
//
//   import aerom
//   robot = aerom.Robot("examples/robots/zhao2022_aerom.urdf")
//   w, v = robot.base_twist(q, qdot)
//   t, pose, stats = aerom.simulate(robot, control_points, T, integrator="magnus6", steps=12,
//                                   base_position_m=[0, 0, 0], base_rpy_deg=[-5, 5, -5])
//   case = aerom.load_case("examples/case3-general.yaml")
//   report = case.plan()                       # PlanReport: report.summary.cost.gamma1, report.write(DIR)
//   terms = case.cost(case.straight_line())    # CostReport: terms.gamma1, terms.dq_deg, ...
//   heavier = case.with_robot(robot.with_body(6, mass=5.0))   # parameter studies in-process
//   s = aerom.sensitivity(robot, control_points, T, wrt="inertia")
#include <array>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>


#include "aerom/collision.hpp"
#include "aerom/cost/sensitivity.hpp"
#include "aerom/kinematics.hpp"
#include "aerom/planning.hpp"
#include "aerom/refine/limit_scale.hpp"
#include "bindings.hpp"

namespace py = pybind11;
using namespace aerom;
using aerom::python::poseRows;
using aerom::python::timeVector;
using aerom::python::toPython;

namespace {

// One edit of a loaded robot (with_payload or with_body), kept so that a pickled robot is rebuilt
// from its URDF text by the same calls.
struct RobotEdit {
  bool payload = false;  // with_payload(mass) if true, else with_body(index, ...)
  int index = 0;
  BodyChange change;
};

struct PyRobot {
  std::shared_ptr<const RobotModel> model;
  std::vector<std::string> warnings;
  std::vector<BodyShape> visuals;  // as loaded; stand-ins only for a robot that came without them
  std::vector<BodyShape> collisions;  // the same for the <collision> shapes
  // What it was made from (the pickled state): the URDF text, its source name, the load options
  // and the edits since. Empty text: a robot that cannot be rebuilt (none the bindings hand out).
  std::string urdf_text, source;
  RobotLoadOptions options;
  std::vector<RobotEdit> edits;
  const RobotModel& m() const { return *model; }
};

PyRobot robotFromText(std::string text, const std::string& source, const RobotLoadOptions& o) {
  LoadedRobot r = loadRobotUrdfString(text, source, o);
  PyRobot out;
  out.model = std::make_shared<const RobotModel>(std::move(r.model));
  out.warnings = std::move(r.warnings);
  out.visuals = std::move(r.visuals);
  out.collisions = std::move(r.collisions);
  out.urdf_text = std::move(text);
  out.source = source;
  out.options = o;
  return out;
}

PyRobot loadRobot(const std::string& path, bool strict, const std::string& end_effector,
                  const std::vector<std::string>& lock_joints) {
  RobotLoadOptions o;
  o.strict = strict;
  o.end_effector = end_effector;
  o.locked_joints = lock_joints;
  // As loadRobotUrdfFile: the file's text, named by its path (which also resolves mesh paths).
  std::string text;
  try {
    text = readTextFile(path);
  } catch (const InputError& e) {
    throw RobotLoadError(e.what());  // a robot that cannot be read is the robot's error, as loadRobotUrdfFile's
  }
  return robotFromText(std::move(text), path, o);
}

PyRobot edited(const PyRobot& r, const RobotEdit& e) {
  PyRobot out = r;
  out.model = std::make_shared<const RobotModel>(e.payload ? withPayload(r.m(), *e.change.mass)
                                                           : withBody(r.m(), e.index, e.change));
  out.edits.push_back(e);
  return out;
}

py::tuple robotState(const PyRobot& r) {
  if (r.urdf_text.empty()) throw py::type_error("Robot: this robot has no URDF text to be pickled from");
  py::list edits;
  for (const auto& e : r.edits) {
    edits.append(py::make_tuple(e.payload, e.index, e.change.mass ? py::cast(*e.change.mass) : py::none(),
                                e.change.com ? py::cast(Eigen::Vector3d(*e.change.com)) : py::none(),
                                e.change.inertia ? py::cast(Eigen::Matrix3d(*e.change.inertia)) : py::none()));
  }
  return py::make_tuple(2, r.urdf_text, r.source, r.options.strict, r.options.end_effector, edits,
                        r.options.locked_joints);
}

// Version 2 added the locked joints; version 1 (none) still loads.
PyRobot robotFromState(const py::tuple& t) {
  const int version = t.size() > 0 ? t[0].cast<int>() : 0;
  if (!((version == 1 && t.size() == 6) || (version == 2 && t.size() == 7)))
    throw py::value_error("Robot: not a pickled aerom.Robot state");
  RobotLoadOptions o;
  o.strict = t[3].cast<bool>();
  o.end_effector = t[4].cast<std::string>();
  if (version == 2) o.locked_joints = t[6].cast<std::vector<std::string>>();
  PyRobot r = robotFromText(t[1].cast<std::string>(), t[2].cast<std::string>(), o);
  for (const auto& item : t[5].cast<py::list>()) {
    const auto e = item.cast<py::tuple>();
    RobotEdit edit;
    edit.payload = e[0].cast<bool>();
    edit.index = e[1].cast<int>();
    if (!e[2].is_none()) edit.change.mass = e[2].cast<double>();
    if (!e[3].is_none()) edit.change.com = e[3].cast<Eigen::Vector3d>();
    if (!e[4].is_none()) edit.change.inertia = e[4].cast<Eigen::Matrix3d>();
    r = edited(r, edit);
  }
  return r;
}

Eigen::Matrix4d homogeneous(const Placement<double>& T) {
  Eigen::Matrix4d H = Eigen::Matrix4d::Identity();
  H.topLeftCorner<3, 3>() = T.R;
  H.topRightCorner<3, 1>() = T.t;
  return H;
}

// One configuration's pair distances as a dict: names, distances (m), nearest points (n x 3).
py::dict distancesDict(const CollisionModel& cm, const CollisionData& data) {
  const Eigen::Index n = static_cast<Eigen::Index>(data.pairs.size());
  std::vector<std::string> names;
  Eigen::VectorXd d(n);
  Eigen::MatrixXd a(n, 3), b(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    names.push_back(cm.pairs()[k].name);
    d[k] = data.pairs[k].distance;
    a.row(k) = data.pairs[k].point_a.transpose();
    b.row(k) = data.pairs[k].point_b.transpose();
  }
  py::dict out;
  out["pairs"] = names;
  out["distance"] = d;
  out["point_a"] = a;
  out["point_b"] = b;
  return out;
}

py::dict shapeDict(const BodyShape& s) {
  py::dict d;
  d["kind"] = shapeKindName(s.kind);
  d["body"] = s.body;
  d["link"] = s.link;
  d["placement"] = homogeneous(s.placement);
  d["size"] = Eigen::Vector3d(s.size);
  d["radius"] = s.radius;
  d["length"] = s.length;
  d["mesh"] = s.mesh;
  d["rgba"] = Eigen::Vector4d(s.rgba);
  d["stand_in"] = s.stand_in;
  return d;
}

void needSize(const Eigen::VectorXd& v, int n, const char* what) {
  if (v.size() != n)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(n) + " entries, got " +
                          std::to_string(v.size()));
  if (!v.allFinite()) throw py::value_error(std::string(what) + ": not finite");
}

// Finite arguments can still overflow (a qdot of 1e308 times the momentum map, a step of 1e-300 s
// in a fixed-step method): a result that is not finite is an error, never handed back as NaN or inf.
template <typename Matrix>
Matrix finiteResult(Matrix m, const char* what) {
  if (!m.allFinite())
    throw py::value_error(std::string(what) + ": the result is not finite (arguments too large or small for doubles)");
  return m;
}

BasePose<double> poseFrom(const Eigen::VectorXd& position_m, const Eigen::VectorXd& rpy_deg) {
  needSize(position_m, 3, "base_position_m");
  needSize(rpy_deg, 3, "base_rpy_deg");
  return basePoseFromRpyDeg(position_m, rpy_deg);
}

// A number argument in [lo, hi] (finite): ValueError naming the function and the argument.
void needInRange(double v, double lo, double hi, const char* function, const char* argument) {
  if (!(v >= lo && v <= hi) || !std::isfinite(v)) {
    std::ostringstream os;
    os << function << ": " << argument << ": must be finite and in [" << lo << ", " << hi << "], got " << v;
    throw py::value_error(os.str());
  }
}

// The CVODE tolerances of a Python call, checked by IntegratorSettings::IsValid (the one place
// for those ranges), its message naming the call's argument instead of the case-file field.
void needTolerances(double rtol, double atol, const char* function) {
  IntegratorSettings s;
  s.rtol = rtol;
  s.atol = atol;
  std::string why;
  if (s.IsValid(&why)) return;
  const std::string prefix = "integrator.";
  if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
  throw py::value_error(std::string(function) + ": " + why);
}

BezierTrajectory<double> trajectoryFor(const PyRobot& r, const Eigen::MatrixXd& control_points, double T) {
  if (!(T >= kMinManeuverTime && T <= kMaxManeuverTime))
    throw py::value_error("T: must be in [0.001, 1e6] s (kMinManeuverTime, kMaxManeuverTime), got " + std::to_string(T));
  if (control_points.rows() != r.m().nq())
    throw py::value_error("control_points: expected " + std::to_string(r.m().nq()) + " rows (one per joint), got " +
                          std::to_string(control_points.rows()));
  if (!control_points.allFinite()) throw py::value_error("control_points: not finite");
  return BezierTrajectory<double>(control_points, T);
}

// A motion given either as a trajectory (read_trajectory's dict: control points, T, the initial
// base pose and the mode, all of it used) or as control points and T with the pose and mode.
struct Motion {
  Eigen::MatrixXd control_points;
  double T = 0;
  bool fixed = false;
  Eigen::VectorXd base_position_m = Eigen::VectorXd::Zero(3), base_rpy_deg = Eigen::VectorXd::Zero(3);
};
Motion motionFrom(const char* function, const std::optional<Eigen::MatrixXd>& control_points, const std::optional<double>& T,
                  const std::optional<bool>& fixed, const std::optional<Eigen::VectorXd>& base_position_m,
                  const std::optional<Eigen::VectorXd>& base_rpy_deg, const py::object& trajectory) {
  const std::string f = function;
  Motion m;
  if (!trajectory.is_none()) {
    if (control_points || T || fixed || base_position_m || base_rpy_deg)
      throw py::value_error(f + ": trajectory: give it alone, or control_points and T (with fixed, "
                                "base_position_m, base_rpy_deg); the trajectory carries all of them");
    const py::dict t = trajectory.cast<py::dict>();
    for (const char* key : {"control_points", "T", "base_initial", "mode"})
      if (!t.contains(key)) throw py::value_error(f + ": trajectory: no '" + key + "' (use read_trajectory)");
    m.control_points = t["control_points"].cast<Eigen::MatrixXd>();
    m.T = t["T"].cast<double>();
    const py::dict b = t["base_initial"].cast<py::dict>();
    m.base_position_m = b["position_m"].cast<Eigen::VectorXd>();
    m.base_rpy_deg = b["rpy_deg"].cast<Eigen::VectorXd>();
    m.fixed = !t["mode"].is_none() && t["mode"].cast<std::string>() == "fixed";
    return m;
  }
  if (!control_points || !T) throw py::value_error(f + ": control_points and T, or trajectory, are needed");
  m.control_points = *control_points;
  m.T = *T;
  m.fixed = fixed.value_or(false);
  if (base_position_m) m.base_position_m = *base_position_m;
  if (base_rpy_deg) m.base_rpy_deg = *base_rpy_deg;
  return m;
}

// Sample times in [0, T], strictly increasing; empty: kSimulateSamples uniform ones.
std::vector<double> sampleTimes(const char* function, const std::vector<double>& samples, double T) {
  std::vector<double> times = samples;
  if (times.empty())
    for (int k = 0; k < kSimulateSamples; ++k) times.push_back(T * k / (kSimulateSamples - 1));
  for (size_t k = 0; k < times.size(); ++k) {
    if (!(times[k] >= 0 && times[k] <= T))
      throw py::value_error(std::string(function) + ": samples[" + std::to_string(k) + "]: must be within [0, T]");
    if (k > 0 && !(times[k] > times[k - 1]))
      throw py::value_error(std::string(function) + ": samples[" + std::to_string(k) + "]: sample times must increase strictly");
  }
  return times;
}

// A case whose problems use another robot of the same joint count (parameter studies).
PlanningCase withRobot(const PlanningCase& c, const PyRobot& r) {
  if (r.m().nq() != c.robot->nq())
    throw py::value_error("with_robot: the robot has " + std::to_string(r.m().nq()) + " joints, the case " +
                          std::to_string(c.robot->nq()));
  PlanningCase out = c;
  // Errors of the new case name the edit too: a failure may be the robot's, not the file's.
  out.source = c.source + " (robot from Case.with_robot)";
  out.robot = r.model;
  out.search_problem.robot = r.model;
  out.refine_problem.robot = r.model;
  out.robot_warnings = r.warnings;
  return out;
}

// A Python Case: the parsed case, and what rebuilds it (its pickled state, in the instance's
// __dict__): the YAML text, source name, base folder and overrides, the URDF text it loaded, and
// the robot it plans with (the file's, or one given to with_robot).
py::object pythonCase(PlanningCase c, const std::string& yaml, const std::string& base_dir, const CaseOverrides& o) {
  const std::string urdf = o.robot_urdf.empty() ? readTextFile(c.robot_path) : o.robot_urdf;
  PyRobot robot;
  robot.options.end_effector = c.robot->end_effector_frame;  // the frame the case chose, or its default
  robot.options.locked_joints = c.lock_joints;
  robot.model = c.robot;
  robot.warnings = c.robot_warnings;
  LoadedRobot shapes = loadRobotUrdfString(urdf, c.robot_path, robot.options);
  robot.visuals = std::move(shapes.visuals);
  robot.collisions = std::move(shapes.collisions);
  robot.urdf_text = urdf;
  robot.source = c.robot_path;
  py::tuple state = py::make_tuple(1, yaml, c.source, base_dir, o.robot_path, o.threads ? py::cast(*o.threads) : py::none(),
                                   o.seed ? py::cast(*o.seed) : py::none(), o.algorithm ? py::cast(*o.algorithm) : py::none(),
                                   urdf);
  py::object out = py::cast(std::move(c));
  out.attr("_state") = state;
  out.attr("_robot") = py::cast(robot);
  out.attr("_robot_replaced") = false;
  return out;
}

py::tuple caseState(const py::object& self) {
  if (!py::hasattr(self, "_state")) throw py::type_error("Case: this case has no source to be pickled from");
  const PyRobot& robot = self.attr("_robot").cast<const PyRobot&>();
  const bool replaced = self.attr("_robot_replaced").cast<bool>();
  return py::make_tuple(self.attr("_state"), replaced ? py::object(robotState(robot)) : py::none());
}

std::pair<PlanningCase, py::dict> caseFromState(const py::tuple& t) {
  if (t.size() != 2) throw py::value_error("Case: not a pickled aerom.Case state");
  const auto st = t[0].cast<py::tuple>();
  if (st.size() != 9 || st[0].cast<int>() != 1) throw py::value_error("Case: not a pickled aerom.Case state");
  CaseOverrides o;
  o.robot_path = st[4].cast<std::string>();
  if (!st[5].is_none()) o.threads = st[5].cast<int>();
  if (!st[6].is_none()) o.seed = st[6].cast<std::uint64_t>();
  if (!st[7].is_none()) o.algorithm = st[7].cast<std::string>();
  o.robot_urdf = st[8].cast<std::string>();
  const std::string yaml = st[1].cast<std::string>(), base_dir = st[3].cast<std::string>();
  py::object c = pythonCase(parsePlanningCase(yaml, st[2].cast<std::string>(), base_dir, o), yaml, base_dir, o);
  PlanningCase pc = c.cast<PlanningCase>();
  py::dict d = c.attr("__dict__");
  if (!t[1].is_none()) {
    PyRobot r = robotFromState(t[1].cast<py::tuple>());
    pc = withRobot(pc, r);
    d["_robot"] = py::cast(r);
    d["_robot_replaced"] = true;
  }
  return {std::move(pc), d};
}

// load_case's and parse_case's keyword overrides (the CLI's --robot, --threads, --seed, --algorithm).
CaseOverrides caseOverrides(const char* who, const std::string& robot, std::optional<int> threads,
                            std::optional<std::uint64_t> seed, std::optional<std::string> algorithm) {
  if (threads && *threads < 1) throw py::value_error(std::string(who) + ": threads must be >= 1");
  CaseOverrides o;
  o.robot_path = robot;
  o.threads = threads;
  o.seed = seed;
  o.algorithm = std::move(algorithm);
  return o;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.attr("__version__") = versionString();
  m.doc() = "aerom: free-floating kinematics, base-pose integration and trajectory planning of an aerial "
            "robotic manipulator";
  py::register_exception<RobotLoadError>(m, "RobotLoadError", PyExc_ValueError);
  py::register_exception<IntegrationError>(m, "IntegrationError", PyExc_RuntimeError);
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  py::class_<PyRobot>(m, "Robot")
      .def(py::init(&loadRobot), py::arg("urdf"), py::arg("strict") = false, py::arg("end_effector") = "",
           py::arg("lock_joints") = std::vector<std::string>{},
           "Load a URDF; `end_effector` names the end-effector link or fixed frame (default: the chain's tip); "
           "`lock_joints` names joints held fixed at zero (rotors, fingers: the joints off the arm)")
      .def_property_readonly("lock_joints", [](const PyRobot& r) { return r.options.locked_joints; })
      .def(py::pickle(&robotState, &robotFromState))
      .def("__repr__",
           [](const PyRobot& r) {
             return "<aerom.Robot '" + r.m().name + "': " + std::to_string(r.m().nq()) + " joints, " +
                    py::str(py::float_(r.m().totalMass())).cast<std::string>() + " kg>";
           })
      .def_property_readonly("name", [](const PyRobot& r) { return r.m().name; })
      .def_property_readonly("end_effector_frame", [](const PyRobot& r) { return r.m().end_effector_frame; })
      .def_property_readonly(
          "joints",
          [](const PyRobot& r) {
            py::list out;
            for (const auto& j : r.m().joints) {
              py::dict d;
              d["name"] = j.name;
              d["child_link"] = j.child_link;
              d["parent_to_joint"] = homogeneous(j.parent_to_joint);
              d["axis"] = Eigen::Vector3d(j.axis);
              d["lower"] = j.lower;
              d["upper"] = j.upper;
              d["velocity_limit"] = j.velocity_limit;
              d["effort_limit"] = j.effort_limit;
              out.append(d);
            }
            return out;
          },
          "Joint i+1 of the chain: its frame in the previous body's frame at q = 0 (4x4; the base's is in frame B), "
          "its unit axis in its own frame, its limits (rad), the URDF's velocity (rad/s) and effort (N m) limits "
          "(0: none given)")
      .def_property_readonly("end_effector_placement",
                             [](const PyRobot& r) { return homogeneous(r.m().link_to_end_effector); },
                             "The end-effector frame in the frame of its body, end_effector_body (4x4)")
      .def_property_readonly("end_effector_body", [](const PyRobot& r) { return r.m().endEffectorBody(); },
                             "The body (1..n) the end-effector frame is fixed to: n unless the frame sits "
                             "mid-arm (the joints after it do not move it)")
      .def_property_readonly(
          "visuals",
          [](const PyRobot& r) {
            py::list out;
            for (const auto& s : r.visuals) out.append(shapeDict(s));
            return out;
          },
          "The drawing: one dict per shape (kind, body 0..n, link, placement 4x4 in the body frame, size, radius, "
          "length, mesh, rgba, stand_in), from the URDF's <visual> elements and stand-ins (geometry.hpp)")
      .def_property_readonly(
          "collisions",
          [](const PyRobot& r) {
            py::list out;
            for (const auto& s : r.collisions) out.append(shapeDict(s));
            return out;
          },
          "The solid: one dict per shape, as `visuals`, from the URDF's <collision> elements and stand-ins")
      .def(
          "distances",
          [](const PyRobot& r, const Eigen::VectorXd& q) {
            needSize(q, r.m().nq(), "q");
            const CollisionModel cm(r.m(), r.collisions);
            CollisionData data(r.m(), cm);
            computeDistances(r.m(), cm, data, q, Placement<double>::Identity());
            return distancesDict(cm, data);
          },
          py::arg("q"),
          "Signed distances (m) of every pair of non-adjacent bodies' collision shapes at q (collision.hpp, FCL): "
          "{pairs (names), distance, point_a, point_b (nearest points, base frame B)}")
      .def(
          "forward_kinematics",
          [](const PyRobot& r, const Eigen::VectorXd& q) {
            needSize(q, r.m().nq(), "q");
            KinematicsData d(r.m());
            bodyPlacements(r.m(), d, q);  // the placements only (no inertias needed)
            std::vector<Eigen::Matrix4d> bodies;
            for (const auto& T : d.link) bodies.push_back(homogeneous(T));
            return py::make_tuple(bodies, homogeneous(d.end_effector));
          },
          py::arg("q"), "(bodies, end_effector): T_B,i (4x4) of body 0 (identity) .. n and T_B,e, in the base frame B")
      .def_property_readonly("nq", [](const PyRobot& r) { return r.m().nq(); })
      .def_property_readonly("total_mass", [](const PyRobot& r) { return r.m().totalMass(); })
      .def_property_readonly("warnings", [](const PyRobot& r) { return r.warnings; })
      .def_property_readonly("body_names",
                             [](const PyRobot& r) {
                               std::vector<std::string> names{r.m().base_link};
                               for (const auto& j : r.m().joints) names.push_back(j.child_link);
                               return names;
                             })
      .def(
          "body",
          [](const PyRobot& r, int index) {
            if (index < 0 || index > r.m().nq())
              throw py::value_error("body: index must be 0 (base) .. " + std::to_string(r.m().nq()));
            const BodyInertia<double>& b = index == 0 ? r.m().base : r.m().links[index - 1];
            py::dict d;
            d["mass"] = b.mass;
            d["com"] = Eigen::Vector3d(b.com);
            d["inertia"] = Eigen::Matrix3d(b.inertia);
            return d;
          },
          py::arg("index"), "Mass (kg), CoM (m, body frame) and inertia about the CoM (kg m^2) of body 0 (base) .. n")
      .def(
          "with_body",
          [](const PyRobot& r, int index, std::optional<double> mass, const py::object& com_arg,
             const py::object& inertia_arg) {
            BodyChange change;
            change.mass = mass;
            // A value of the wrong shape or type is the argument's ValueError, not pybind11's cast error.
            const auto as = [](const py::object& v, const char* what, auto type_tag) {
              using T = typename decltype(type_tag)::type;
              try {
                return v.cast<T>();
              } catch (const py::cast_error&) {
                throw py::value_error(std::string("with_body: ") + what + ": got " + py::repr(v).cast<std::string>());
              }
            };
            if (!com_arg.is_none()) {
              const auto com = as(com_arg, "com: expected 3 numbers (m)", std::common_type<std::vector<double>>{});
              if (com.size() != 3) throw py::value_error("with_body: com needs 3 entries");
              change.com = Eigen::Vector3d(com[0], com[1], com[2]);
            }
            if (!inertia_arg.is_none()) {
              const auto rows = as(inertia_arg, "inertia: expected a 3x3 matrix (kg m^2)",
                                   std::common_type<std::vector<std::vector<double>>>{});
              Eigen::Matrix3d I;
              if (rows.size() != 3) throw py::value_error("with_body: inertia must be 3x3");
              for (int i = 0; i < 3; ++i) {
                if (rows[i].size() != 3) throw py::value_error("with_body: inertia must be 3x3");
                for (int k = 0; k < 3; ++k) I(i, k) = rows[i][k];
              }
              change.inertia = I;
            }
            // withBody checks the values and the result (std::invalid_argument: ValueError).
            RobotEdit edit;
            edit.index = index;
            edit.change = change;
            return edited(r, edit);
          },
          py::arg("index"), py::arg("mass") = py::none(), py::arg("com") = py::none(), py::arg("inertia") = py::none(),
          "A copy of the robot with body `index` (0 = base, 1..n links) changed (kg, m in the body frame, "
          "kg m^2 about the CoM); ValueError on a bad value or a robot too large for doubles. `warnings` stay "
          "those of the loaded file")
      .def(
          "with_payload",
          [](const PyRobot& r, double mass) {
            RobotEdit edit;
            edit.payload = true;
            edit.change.mass = mass;
            return edited(r, edit);
          },
          py::arg("mass"),
          "A copy with a point payload (kg) at the end-effector frame origin, merged into the last link "
          "(parallel-axis theorem)")
      .def(
          "base_twist",
          [](const PyRobot& r, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, bool fixed) {
            needSize(q, r.m().nq(), "q");
            needSize(qd, r.m().nq(), "qdot");
            KinematicsData d(r.m());
            const BaseTwist<double> t = baseTwist(r.m(), d, q, qd, fixed ? BaseMode::Fixed : BaseMode::Free);
            return py::make_tuple(finiteResult(Eigen::Vector3d(t.angular), "base_twist"),
                                  finiteResult(Eigen::Vector3d(t.linear), "base_twist"));
          },
          py::arg("q"), py::arg("qdot"), py::arg("fixed") = false,
          "Base body twist (w0 rad/s, v0 m/s of the base CoM), both in the base frame, from zero momentum")
      .def(
          "base_twist_derivative",
          [](const PyRobot& r, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
            needSize(q, r.m().nq(), "q");
            needSize(qd, r.m().nq(), "qdot");
            KinematicsData d(r.m());
            forwardKinematics(r.m(), d, q);
            computeMomentumMatrices(r.m(), d);
            computeBaseTwistDerivative(r.m(), d, qd);
            return finiteResult(Eigen::MatrixXd(d.dtwist_dq), "base_twist_derivative");
          },
          py::arg("q"), py::arg("qdot"), "d[v0; w0]/dq at fixed qdot (6xn, rows [linear; angular], base frame)")
      .def(
          "momentum_matrices",
          [](const PyRobot& r, const Eigen::VectorXd& q) {
            needSize(q, r.m().nq(), "q");
            KinematicsData d(r.m());
            forwardKinematics(r.m(), d, q);
            computeMomentumMatrices(r.m(), d);
            return py::make_tuple(finiteResult(Eigen::MatrixXd(d.Hb), "momentum_matrices"),
                                  finiteResult(Eigen::MatrixXd(d.Hbm), "momentum_matrices"));
          },
          py::arg("q"), "(H_b 6x6, H_bm 6xn), rows [linear; angular], in the base frame")
      .def(
          "generalized_jacobian",
          [](const PyRobot& r, const Eigen::VectorXd& q) {
            needSize(q, r.m().nq(), "q");
            KinematicsData d(r.m());
            forwardKinematics(r.m(), d, q);
            computeGeneralizedJacobian(r.m(), d);
            return finiteResult(Eigen::MatrixXd(d.Jg), "generalized_jacobian");
          },
          py::arg("q"), "J_g = J_m - J_b H_b^-1 H_bm (6xn, rows [v_e; w_e], base frame)");

  // The name tables the case file and the CLI use (one spelling everywhere).
  m.def("integrator_names", [] { return integratorNames(); }, "The integrator names (integrator.method, --integrator, integrator=)");
  m.def("search_algorithm_names", &searchAlgorithmNames,
        "The search algorithms' names, from the registry (search.algorithm, aerom plan --algorithm, load_case(algorithm=))");
  m.def("sensitivity_wrt_names", &sensitivityWrtNames, "The sensitivity parameter sets (sensitivity wrt=, --wrt)");

  m.def(
      "simulate",
      [](const PyRobot& r, std::optional<Eigen::MatrixXd> control_points, std::optional<double> T_arg,
         const std::string& integrator, int steps, double rtol, double atol, const std::vector<double>& samples,
         std::optional<bool> fixed_arg, std::optional<Eigen::VectorXd> base_position_m,
         std::optional<Eigen::VectorXd> base_rpy_deg, const py::object& trajectory) {
        const Motion motion = motionFrom("simulate", control_points, T_arg, fixed_arg, base_position_m, base_rpy_deg, trajectory);
        const bool fixed = motion.fixed;
        const double T = motion.T;
        IntegratorSettings s;
        s.kind = integratorFromName(integrator);
        // The case file's cap on fixed steps: beyond it a run takes minutes and gigabytes (one
        // pose row per step).
        needInRange(steps, 1, kMaxFixedSteps, "simulate", "steps");
        needTolerances(rtol, atol, "simulate");
        s.steps = steps;
        s.rtol = rtol;
        s.atol = atol;
        const BezierTrajectory<double> traj = trajectoryFor(r, motion.control_points, T);
        const std::vector<double> times = sampleTimes("simulate", samples, T);
        const BasePoseSolution sol = integrateBasePose(r.m(), traj, fixed ? BaseMode::Fixed : BaseMode::Free,
                                                       poseFrom(motion.base_position_m, motion.base_rpy_deg), s, times);
        const DriftMeasures dm = driftMeasures(r.m(), traj, sol);
        py::dict stats;
        stats["twist_evaluations"] = sol.stats.twist_evaluations;
        stats["steps"] = sol.stats.steps;
        stats["com_drift_m"] = dm.com_drift;
        stats["quaternion_norm_drift"] = dm.quaternion_norm_drift;
        return py::make_tuple(timeVector(sol), finiteResult(poseRows(sol), "simulate"), stats);
      },
      // Defaults: IntegratorSettings' and kSimulateSamples, as `aerom simulate`'s.
      py::arg("robot"), py::arg("control_points") = py::none(), py::arg("T") = py::none(),
      py::arg("integrator") = integratorName(IntegratorSettings{}.kind), py::arg("steps") = IntegratorSettings{}.steps,
      py::arg("rtol") = IntegratorSettings{}.rtol, py::arg("atol") = IntegratorSettings{}.atol,
      py::arg("samples") = std::vector<double>{}, py::arg("fixed") = py::none(), py::arg("base_position_m") = py::none(),
      py::arg("base_rpy_deg") = py::none(), py::arg("trajectory") = py::none(),
      "Integrate the base pose along a Bezier trajectory from the given initial pose (inertial; rpy in deg, "
      "R = Rz(yaw) Ry(pitch) Rx(roll); default at rest at the origin, free base), or along `trajectory` "
      "(read_trajectory's dict: its pose and mode are used). Returns (t, pose[qw qx qy qz px py pz], stats). "
      "Fixed-step methods return their step nodes; CVODE the sample times (default 201, uniform).");

  m.def(
      "joint_torques",
      [](const PyRobot& r, std::optional<Eigen::MatrixXd> control_points, std::optional<double> T_arg,
         const std::vector<double>& samples, std::optional<bool> fixed_arg, std::optional<Eigen::VectorXd> base_rpy_deg,
         std::optional<Eigen::VectorXd> gravity_m_s2, const py::object& trajectory) {
        const Motion motion =
            motionFrom("joint_torques", control_points, T_arg, fixed_arg, std::nullopt, base_rpy_deg, trajectory);
        Eigen::VectorXd gravity = Eigen::VectorXd::Zero(3);
        if (!trajectory.is_none()) {
          if (gravity_m_s2)
            throw py::value_error("joint_torques: gravity_m_s2: the trajectory carries it (its 'gravity_m_s2')");
          const py::dict t = trajectory.cast<py::dict>();
          if (t.contains("gravity_m_s2")) gravity = t["gravity_m_s2"].cast<Eigen::VectorXd>();
        } else if (gravity_m_s2) {
          gravity = *gravity_m_s2;
        }
        if (gravity.size() != 3) throw py::value_error("joint_torques: gravity_m_s2: expected 3 numbers (m/s^2)");
        const BezierTrajectory<double> traj = trajectoryFor(r, motion.control_points, motion.T);
        const BaseMode mode = motion.fixed ? BaseMode::Fixed : BaseMode::Free;
        const Vec3<double> gravity_base =
            gravityInBase(poseFrom(motion.base_position_m, motion.base_rpy_deg), Vec3<double>(gravity));
        const std::vector<double> times = sampleTimes("joint_torques", samples, motion.T);
        const int n = r.m().nq();
        Eigen::MatrixXd tau(times.size(), n);
        Eigen::VectorXd q(n), qd(n), qdd(n);
        for (size_t k = 0; k < times.size(); ++k) {
          traj.evaluate(times[k], &q, &qd, &qdd);
          tau.row(static_cast<Eigen::Index>(k)) = jointTorques(r.m(), q, qd, qdd, mode, gravity_base).tau.transpose();
        }
        const std::vector<TorquePeak> peaks = torquePeaks(r.m(), traj, mode, gravity_base);
        std::vector<double> peak(n), when(n);
        for (int i = 0; i < n; ++i) peak[i] = peaks[i].peak_abs, when[i] = peaks[i].time;
        py::dict out;
        out["t"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size())));
        out["tau"] = finiteResult(tau, "joint_torques");
        out["exact_peak_abs_Nm"] = peak;
        out["exact_peak_time_s"] = when;
        return out;
      },
      py::arg("robot"), py::arg("control_points") = py::none(), py::arg("T") = py::none(),
      py::arg("samples") = std::vector<double>{}, py::arg("fixed") = py::none(), py::arg("base_rpy_deg") = py::none(),
      py::arg("gravity_m_s2") = py::none(), py::arg("trajectory") = py::none(),
      "The motors' torques of a Bezier motion (cost/dynamics.hpp: free-floating inverse dynamics, zero momentum, no "
      "gravity; fixed=True: fixed base, in the field gravity_m_s2 (inertial, m/s^2) with the base at base_rpy_deg), "
      "at `samples` (s; default 201, uniform) or along `trajectory` (read_trajectory's dict, its mode, pose and "
      "gravity). Returns {t, tau (samples x n, N m), exact_peak_abs_Nm, exact_peak_time_s} (the peaks polished by "
      "Brent, as summary.json's joint_torques)");

  m.def(
      "sensitivity",
      [](const PyRobot& r, std::optional<Eigen::MatrixXd> control_points, std::optional<double> T_arg,
         const std::string& wrt, double rtol, double atol, std::optional<bool> fixed_arg,
         std::optional<Eigen::VectorXd> base_position_m, std::optional<Eigen::VectorXd> base_rpy_deg,
         const py::object& trajectory) {
        const Motion motion =
            motionFrom("sensitivity", control_points, T_arg, fixed_arg, base_position_m, base_rpy_deg, trajectory);
        SensitivityRequest q;
        try {
          q.wrt = wrtFromName(wrt);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(std::string("sensitivity: ") + e.what());
        }
        q.mode = motion.fixed ? BaseMode::Fixed : BaseMode::Free;
        q.initial = q.reference = poseFrom(motion.base_position_m, motion.base_rpy_deg);
        needTolerances(rtol, atol, "sensitivity");
        q.cvode.kind = IntegratorKind::CvodeAdams;
        q.cvode.rtol = rtol;
        q.cvode.atol = atol;
        const SensitivityResult s = cvodesSensitivities(r.m(), trajectoryFor(r, motion.control_points, motion.T), q);
        py::dict d;
        d["outputs"] = s.outputs;
        d["parameters"] = s.parameters;
        d["values"] = s.values;
        d["jacobian"] = s.jacobian;
        return d;
      },
      // Defaults: SensitivityRequest's, as `aerom sensitivity`'s.
      py::arg("robot"), py::arg("control_points") = py::none(), py::arg("T") = py::none(),
      py::arg("wrt") = sensitivityWrtNames()[0], py::arg("rtol") = SensitivityRequest{}.cvode.rtol,
      py::arg("atol") = SensitivityRequest{}.cvode.atol, py::arg("fixed") = py::none(),
      py::arg("base_position_m") = py::none(), py::arg("base_rpy_deg") = py::none(), py::arg("trajectory") = py::none(),
      "CVODES forward sensitivities of (p(T) m, log R(T) rad, Gamma_1 squared norm) with respect to the control "
      "points or each body's mass and principal moments, from the given initial pose (default at rest at the "
      "origin, free base) or along `trajectory` (read_trajectory's dict: its pose and mode, as `aerom sensitivity` "
      "takes them; a held base's entries are all zero): dict(outputs, parameters, values, jacobian)");

  python::bindPlanReport(m);
  py::class_<PlanningCase>(m, "Case", py::dynamic_attr())
      .def(py::pickle(&caseState, &caseFromState))
      .def("__repr__",
           [](const PlanningCase& c) {
             return "<aerom.Case '" + c.name + "' (" + c.source + "): " + std::to_string(c.robot->nq()) +
                    " joints, " + std::to_string(c.refine_problem.decisionSize()) + " decision variables>";
           })
      .def_readonly("name", &PlanningCase::name)
      .def_readonly("source", &PlanningCase::source)
      .def_property_readonly("robot", [](const py::object& self) -> py::object {
        if (py::hasattr(self, "_robot")) return self.attr("_robot");
        const PlanningCase& c = self.cast<const PlanningCase&>();
        PyRobot r;  // a case made without its source (no URDF text: it does not pickle)
        r.model = c.robot;
        r.warnings = c.robot_warnings;
        r.visuals = withStandIns(*c.robot, {});
        r.collisions = withStandIns(*c.robot, {}, /*base_box=*/false);
        return py::cast(r);
      })
      .def_property_readonly("inputs", [](const PlanningCase& c) { return toPython(c.echo); })
      .def_property_readonly(
          "collision_pairs",
          [](const PlanningCase& c) {
            std::vector<std::string> names;
            if (c.refine_problem.collision)
              for (const auto& pr : c.refine_problem.collision->pairs()) names.push_back(pr.name);
            return names;
          },
          "The pairs constraints.collision keeps apart (empty without it)")
      .def(
          "distances",
          [](const PlanningCase& c, const Eigen::VectorXd& x, const std::vector<double>& samples) {
            const PlanningProblem& p = c.refine_problem;
            if (!p.collision) throw py::value_error("distances: the case has no constraints.collision");
            needSize(x, p.decisionSize(), "x");
            const std::vector<double> times = sampleTimes("distances", samples, p.T);
            const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
            const BasePoseSolution sol =
                integrateBasePose(p.model(), traj, p.mode, p.base_initial, referenceIntegratorSettings(), times);
            CollisionData data(p.model(), *p.collision);
            Eigen::MatrixXd d(times.size(), p.collision->pairs().size());
            Eigen::VectorXd q(p.model().nq());
            for (size_t k = 0; k < times.size(); ++k) {
              traj.evaluate(times[k], &q);
              computeDistances(p.model(), *p.collision, data, q, basePlacement(sol.pose[k]));
              for (size_t j = 0; j < data.pairs.size(); ++j) d(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(j)) = data.pairs[j].distance;
            }
            py::dict out;
            out["t"] = Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size())));
            std::vector<std::string> names;
            for (const auto& pr : p.collision->pairs()) names.push_back(pr.name);
            out["pairs"] = names;
            out["distance"] = finiteResult(d, "distances");
            out["margin_m"] = p.collision_margin;
            return out;
          },
          py::arg("x"), py::arg("samples") = std::vector<double>{},
          "Signed distances (m) of the case's collision pairs along the motion of decision vector x, at `samples` (s; "
          "default 201, uniform), the base pose from the reference integration (CVODE Adams, rtol 1e-12): "
          "{t, pairs, distance (samples x pairs), margin_m}")
      .def_readonly("case_warnings", &PlanningCase::case_warnings,
                    "Findings about the case, each naming the file and field (as summary.json's case_warnings)")
      .def_readonly("robot_warnings", &PlanningCase::robot_warnings)
      .def(
          "least_limit_scales",
          [](const PlanningCase& c, int samples, bool tight) {
            py::list out;
            for (const JointLimitScale& s :
                 leastLimitScales(c.refine_problem.formulation, c.refine_problem.T, c.refine_problem.limits, samples, tight)) {
              py::dict d;
              d["joint"] = s.joint;
              d["lower"] = s.lower;
              d["upper"] = s.upper;
              d["peak_qdot"] = s.peak_qdot;
              d["peak_qddot"] = s.peak_qddot;
              d["unattainable"] = s.unattainable();
              out.append(d);
            }
            return out;
          },
          py::arg("samples") = kLimitScaleSamples, py::arg("tight") = false,
          "leastLimitScales (refine/limit_scale.hpp): per joint with a velocity or acceleration limit, in the "
          "general formulation with qf given, the least factor by which its two limits would have to be raised "
          "for a curve of the case's degree to keep them: {joint (0-based), lower, upper, peak_qdot (rad/s), "
          "peak_qddot (rad/s^2) of the LP's curve, unattainable (lower > 1 + 1e-6)}")
      .def_property_readonly("T", [](const PlanningCase& c) { return c.refine_problem.T; })
      .def_property_readonly("decision_size", [](const PlanningCase& c) { return c.refine_problem.decisionSize(); })
      .def("straight_line", [](const PlanningCase& c) { return c.refine_problem.formulation.straightLineDecision(); },
           "The decision vector of the straight line from q0 to qf")
      .def(
          "control_points",
          [](const PlanningCase& c, const Eigen::VectorXd& x) {
            needSize(x, c.refine_problem.decisionSize(), "x");
            return c.refine_problem.formulation.controlPoints(x.data());
          },
          py::arg("x"), "Control points (n x (m+1), rad) of a decision vector")
      .def(
          "decision",
          [](const PlanningCase& c, const Eigen::MatrixXd& control_points) {
            const BezierFormulation& f = c.refine_problem.formulation;
            const Eigen::MatrixXd P0 = f.controlPoints(f.straightLineDecision().data());
            if (control_points.rows() != P0.rows() || control_points.cols() != P0.cols())
              throw py::value_error("decision: control_points: expected " + std::to_string(P0.rows()) + " x " +
                                    std::to_string(P0.cols()) + " (joints x degree + 1)");
            if (!control_points.allFinite()) throw py::value_error("decision: control_points: not finite");
            try {
              return f.decisionFromControlPoints(control_points);
            } catch (const std::exception& e) {
              throw py::value_error(std::string("decision: ") + e.what());
            }
          },
          py::arg("control_points"),
          "The decision vector of control points of this case's formulation (the inverse of control_points; "
          "with a free end the last points are decisions too)")
      .def(
          "cost",
          [](const PlanningCase& c, const Eigen::VectorXd& x, const std::string& integration) {
            needSize(x, c.refine_problem.decisionSize(), "x");
            CostIntegration which;
            try {
              which = costIntegrationFromName(integration);
            } catch (const std::invalid_argument& e) {
              throw py::value_error(std::string("cost: integration: ") + e.what());
            }
            return caseCost(c, x, which);
          },
          py::arg("x"), py::arg("integration") = "reference",
          "The cost terms of a decision vector, as `aerom cost` prints them: integration 'reference' (CVODE "
          "Adams at rtol 1e-12, a plan's `cost`), 'refine' (the case's refine discretization) or 'search'; "
          "the report's `integrator` names it")
      .def(
          "plan",
          [](const PlanningCase& c) {
            py::gil_scoped_release release;
            return python::PlanResultForPython{c, planCase(c)};
          },
          "Search, then refine: an aerom.PlanReport (its summary is summary.json as typed fields; write(DIR) "
          "writes the plan folder as `aerom plan` does)")
      .def(
          "with_robot",
          [](const py::object& self, const PyRobot& r) {
            py::object out = py::cast(withRobot(self.cast<const PlanningCase&>(), r));
            if (py::hasattr(self, "_state")) {
              out.attr("_state") = self.attr("_state");
              out.attr("_robot") = py::cast(r);
              out.attr("_robot_replaced") = true;
            }
            return out;
          },
          py::arg("robot"),
           "The same case with another robot of the same joint count (e.g. Robot.with_body for a payload)");

  m.def(
      "load_case",
      [](const std::string& path, const std::string& robot, std::optional<int> threads, std::optional<std::uint64_t> seed,
         std::optional<std::string> algorithm) {
        // As loadPlanningCase, keeping the text for pickling.
        const CaseOverrides o = caseOverrides("load_case", robot, threads, seed, algorithm);
        const std::string yaml = readTextFile(path);
        const std::string base_dir = std::filesystem::path(path).parent_path().string();
        return pythonCase(parsePlanningCase(yaml, path, base_dir, o), yaml, base_dir, o);
      },
      py::arg("path"), py::arg("robot") = "", py::arg("threads") = py::none(), py::arg("seed") = py::none(),
      py::arg("algorithm") = py::none(), "Parse and validate a case file (docs/case-files.md); InputError names the field");
  m.def(
      "parse_case",
      [](const std::string& yaml, const std::string& source_name, const std::string& base_dir, const std::string& robot,
         std::optional<int> threads, std::optional<std::uint64_t> seed, std::optional<std::string> algorithm) {
        const CaseOverrides o = caseOverrides("parse_case", robot, threads, seed, algorithm);
        return pythonCase(parsePlanningCase(yaml, source_name, base_dir, o), yaml, base_dir, o);
      },
      py::arg("yaml"), py::arg("source_name") = "<string>", py::arg("base_dir") = ".", py::arg("robot") = "",
      py::arg("threads") = py::none(), py::arg("seed") = py::none(), py::arg("algorithm") = py::none(),
      "Parse case YAML given as text (a relative robot path is taken from base_dir); the overrides as load_case");
  m.def(
      "mesh_triangles",
      [](const std::string& path, const Eigen::Vector3d& scale) {
        // std::invalid_argument (a file that cannot be read, no triangles) is pybind11's ValueError.
        const std::vector<std::array<Vec3<double>, 3>> tris = readMeshTriangles(path, scale);
        py::array_t<double> out({static_cast<py::ssize_t>(tris.size()), py::ssize_t{3}, py::ssize_t{3}});
        auto a = out.mutable_unchecked<3>();
        for (size_t k = 0; k < tris.size(); ++k)
          for (int c = 0; c < 3; ++c)
            for (int d = 0; d < 3; ++d) a(static_cast<py::ssize_t>(k), c, d) = tris[k][c][d];
        return out;
      },
      py::arg("path"), py::arg("scale") = Eigen::Vector3d::Ones(),
      "The triangles (k x 3 x 3, m) of a mesh file in its shape frame, as the collision hull reads it "
      "(collision.hpp: Assimp, STL, OBJ, COLLADA, ...; node transforms applied, a COLLADA <up_axis> not), "
      "each vertex times scale (the URDF's): what aerom.view draws");
  m.def(
      "read_trajectory",
      [](const std::string& path, int joints) {
        const TrajectoryFile f = readTrajectoryFile(path, joints);
        py::dict d;
        d["T"] = f.trajectory.duration();
        d["control_points"] = f.trajectory.controlPoints();
        d["base_initial"] = toPython(poseJson(f.base_initial));
        d["mode"] = f.mode ? py::object(py::str(baseModeName(*f.mode))) : py::none();
        d["gravity_m_s2"] = Eigen::VectorXd(f.gravity);
        return d;
      },
      py::arg("path"), py::arg("joints"),
      "Read a TRAJ.json (what `aerom plan` writes as trajectory.json): dict(T, control_points, base_initial, mode, "
      "gravity_m_s2); simulate(robot, trajectory=...) and joint_torques(robot, trajectory=...) use all of it");
}
