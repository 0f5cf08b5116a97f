// Python bindings (pybind11): the robot model, the base twist map, base-pose integration, the cost
// terms of a case, and the planner, for research scripts. numpy arrays in, numpy arrays out; SI
// units and radians, as everywhere in aerom.
//
//   import sys; sys.path.insert(0, "build/python"); import aerom
//   robot = aerom.Robot("examples/robots/zhao2022_aerom.urdf")
//   w, v = robot.base_twist(q, qdot)
//   t, pose = aerom.simulate(robot, control_points, T, integrator="magnus6", steps=12)
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "aerom/integrators.hpp"
#include "aerom/kinematics.hpp"

namespace py = pybind11;
using namespace aerom;

namespace {

struct PyRobot {
  explicit PyRobot(const std::string& path, bool strict) {
    RobotLoadOptions o;
    o.strict = strict;
    LoadedRobot r = loadRobotUrdfFile(path, o);
    model = std::move(r.model);
    warnings = std::move(r.warnings);
  }
  RobotModel model;
  std::vector<std::string> warnings;
};

}  // namespace

PYBIND11_MODULE(aerom, m) {
  m.doc() = "aerom: free-floating kinematics and base-pose integration of an aerial robotic manipulator";
  py::register_exception<RobotLoadError>(m, "RobotLoadError", PyExc_ValueError);
  py::register_exception<IntegrationError>(m, "IntegrationError", PyExc_RuntimeError);

  py::class_<PyRobot>(m, "Robot")
      .def(py::init<const std::string&, bool>(), py::arg("urdf"), py::arg("strict") = false)
      .def_property_readonly("nq", [](const PyRobot& r) { return r.model.nq(); })
      .def_property_readonly("total_mass", [](const PyRobot& r) { return r.model.totalMass(); })
      .def_property_readonly("warnings", [](const PyRobot& r) { return r.warnings; })
      .def(
          "base_twist",
          [](const PyRobot& r, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, bool fixed) {
            if (q.size() != r.model.nq() || qd.size() != r.model.nq())
              throw py::value_error("base_twist: q and qdot need " + std::to_string(r.model.nq()) + " entries");
            KinematicsData d(r.model);
            const BaseTwist<double> t = baseTwist(r.model, d, q, qd, fixed ? BaseMode::Fixed : BaseMode::Free);
            return py::make_tuple(Eigen::Vector3d(t.angular), Eigen::Vector3d(t.linear));
          },
          py::arg("q"), py::arg("qdot"), py::arg("fixed") = false,
          "Base body twist (w0 rad/s, v0 m/s of the base CoM), both in the base frame, from zero momentum")
      .def(
          "momentum_matrices",
          [](const PyRobot& r, const Eigen::VectorXd& q) {
            KinematicsData d(r.model);
            forwardKinematics(r.model, d, q);
            computeMomentumMatrices(r.model, d);
            return py::make_tuple(Eigen::MatrixXd(d.Hb), Eigen::MatrixXd(d.Hbm));
          },
          py::arg("q"), "(H_b 6x6, H_bm 6xn), rows [linear; angular], in the base frame")
      .def(
          "generalized_jacobian",
          [](const PyRobot& r, const Eigen::VectorXd& q) {
            KinematicsData d(r.model);
            forwardKinematics(r.model, d, q);
            computeGeneralizedJacobian(r.model, d);
            return Eigen::MatrixXd(d.Jg);
          },
          py::arg("q"), "J_g = J_m - J_b H_b^-1 H_bm (6xn, rows [v_e; w_e], base frame)");

  m.def(
      "simulate",
      [](const PyRobot& r, const Eigen::MatrixXd& control_points, double T, const std::string& integrator,
         int steps, double rtol, double atol, const std::vector<double>& samples, bool fixed) {
        IntegratorSettings s;
        s.kind = integratorFromName(integrator);
        s.steps = steps;
        s.rtol = rtol;
        s.atol = atol;
        std::vector<double> times = samples;
        if (times.empty())
          for (int k = 0; k <= 200; ++k) times.push_back(T * k / 200);
        const BezierTrajectory<double> traj(control_points, T);
        const BasePoseSolution sol = integrateBasePose(r.model, traj, fixed ? BaseMode::Fixed : BaseMode::Free,
                                                       BasePose<double>{}, s, times);
        Eigen::MatrixXd pose(sol.time.size(), 7);  // qw qx qy qz px py pz
        for (size_t k = 0; k < sol.time.size(); ++k) {
          const auto& x = sol.pose[k];
          pose.row(k) << x.attitude.w(), x.attitude.x(), x.attitude.y(), x.attitude.z(), x.position.transpose();
        }
        const DriftMeasures dm = driftMeasures(r.model, traj, sol);
        py::dict stats;
        stats["twist_evaluations"] = sol.stats.twist_evaluations;
        stats["steps"] = sol.stats.steps;
        stats["com_drift_m"] = dm.com_drift;
        stats["quaternion_norm_drift"] = dm.quaternion_norm_drift;
        return py::make_tuple(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(sol.time.data(), sol.time.size())),
                              pose, stats);
      },
      py::arg("robot"), py::arg("control_points"), py::arg("T"), py::arg("integrator") = "magnus6",
      py::arg("steps") = 12, py::arg("rtol") = 1e-10, py::arg("atol") = 1e-12,
      py::arg("samples") = std::vector<double>{}, py::arg("fixed") = false,
      "Integrate the base pose (initial pose identity) along a Bezier trajectory. Returns (t, pose[qw qx qy qz px py "
      "pz], stats). Fixed-step methods return their step nodes; CVODE the sample times (default 201).");
}
