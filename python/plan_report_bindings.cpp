// Python bindings of the typed plan report (aerom/planning/plan_report.hpp): Case.plan() returns
// an aerom.PlanReport whose `summary` mirrors the C++ PlanSummary field for field (read-only), so
// scripts and the sweep read figures by name, as the C++ code does; summary.to_json() is
// summary.json's content, and PlanReport.write(DIR) writes the plan folder as `aerom plan` does.
#include "bindings.hpp"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace aerom {
namespace python {

py::object toPython(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

Eigen::MatrixXd poseRows(const BasePoseSolution& sol) {
  Eigen::MatrixXd pose(sol.time.size(), 7);
  for (size_t k = 0; k < sol.time.size(); ++k) {
    const auto& x = sol.pose[k];
    pose.row(k) << x.attitude.w(), x.attitude.x(), x.attitude.y(), x.attitude.z(), x.position.transpose();
  }
  return pose;
}

Eigen::VectorXd timeVector(const BasePoseSolution& sol) {
  return Eigen::Map<const Eigen::VectorXd>(sol.time.data(), static_cast<Eigen::Index>(sol.time.size()));
}

namespace {

template <typename T>
py::dict asDict(const T& value) {
  return toPython(value.toJson());
}

void bindCostReport(py::module_& m) {
  py::class_<IntegrationUsed>(m, "IntegrationUsed", "Which integration measured a set of cost terms")
      .def_readonly("method", &IntegrationUsed::method)
      .def_readonly("rtol", &IntegrationUsed::rtol)
      .def_readonly("atol", &IntegrationUsed::atol)
      .def_readonly("steps", &IntegrationUsed::steps)
      .def_readonly("quadrature_panels", &IntegrationUsed::quadrature_panels);
  py::class_<CostReport>(m, "CostReport", "The cost terms (summary.json cost, cost_refine_discretization, ...)")
      .def_readonly("gamma1", &CostReport::gamma1)
      .def_readonly("gamma2", &CostReport::gamma2)
      .def_readonly("total", &CostReport::total)
      .def_readonly("norm", &CostReport::norm)
      .def_readonly("dq_deg", &CostReport::dq_deg)
      .def_readonly("base_error_position_m", &CostReport::base_error_position_m)
      .def_readonly("base_error_attitude_deg", &CostReport::base_error_attitude_deg)
      .def_readonly("limit_violation_hull", &CostReport::limit_violation_hull)
      .def_readonly("integrator", &CostReport::integrator)
      .def_property_readonly("dq_max_deg", &CostReport::dqMaxDeg)
      .def("to_json", &asDict<CostReport>);
}

void bindSections(py::module_& m) {
  py::class_<BaseDisturbance>(m, "BaseDisturbance",
                              "The base's peak and final deviation from its initial pose (attitude: the distance on "
                              "SO(3), at most 180 deg), and angle_turned_deg, the angle it turned through (every turn)")
      .def_readonly("peak_attitude_deg", &BaseDisturbance::peak_attitude_deg)
      .def_readonly("angle_turned_deg", &BaseDisturbance::angle_turned_deg)
      .def_readonly("peak_position_m", &BaseDisturbance::peak_position_m)
      .def_readonly("final_attitude_deg", &BaseDisturbance::final_attitude_deg)
      .def_readonly("final_position_m", &BaseDisturbance::final_position_m);
  py::class_<BaseToDesired>(m, "BaseToDesired", "The final base pose against the desired one")
      .def_readonly("attitude_error_deg", &BaseToDesired::attitude_error_deg)
      .def_readonly("position_error_m", &BaseToDesired::position_error_m);
  py::class_<JointLimitReport>(m, "JointLimitReport", "One joint's exact extrema and margins (limit - peak)")
      .def_readonly("joint", &JointLimitReport::joint)
      .def_readonly("q_range_deg", &JointLimitReport::q_range_deg)
      .def_readonly("peak_qdot_deg_s", &JointLimitReport::peak_qdot_deg_s)
      .def_readonly("peak_qddot_deg_s2", &JointLimitReport::peak_qddot_deg_s2)
      .def_readonly("peak_qdot_over_limit", &JointLimitReport::peak_qdot_over_limit)
      .def_readonly("peak_qddot_over_limit", &JointLimitReport::peak_qddot_over_limit)
      .def_readonly("margin_q_deg", &JointLimitReport::margin_q_deg)
      .def_readonly("margin_qdot_deg_s", &JointLimitReport::margin_qdot_deg_s)
      .def_readonly("margin_qddot_deg_s2", &JointLimitReport::margin_qddot_deg_s2)
      .def_readonly("respected", &JointLimitReport::respected);
  py::class_<LimitsReport>(m, "LimitsReport", "Eq. (19) at the exact extrema, torque limits folded in")
      .def_readonly("respected", &LimitsReport::respected)
      .def_readonly("joints", &LimitsReport::joints);
  py::class_<SearchReport>(m, "SearchReport", "The search stage")
      .def_readonly("algorithm", &SearchReport::algorithm)
      .def_readonly("iterations", &SearchReport::iterations)
      .def_readonly("stop_reason", &SearchReport::stop_reason)
      .def_readonly("evaluations", &SearchReport::evaluations)
      .def_readonly("best_objective", &SearchReport::best_objective)
      .def_readonly("best_violation", &SearchReport::best_violation)
      .def_readonly("warnings", &SearchReport::warnings);
  py::class_<RefinedCandidate>(m, "RefinedCandidate", "One refine start and where it ended")
      .def_readonly("label", &RefinedCandidate::label)
      .def_readonly("refined", &RefinedCandidate::refined)
      .def_readonly("status", &RefinedCandidate::status)
      .def_readonly("evaluations", &RefinedCandidate::evaluations)
      .def_readonly("solves", &RefinedCandidate::solves)
      .def_readonly("limit_rows", &RefinedCandidate::limit_rows)
      .def_readonly("closest_approach", &RefinedCandidate::closest_approach)
      .def_readonly("constraint_norm", &RefinedCandidate::constraint_norm)
      .def_readonly("objective", &RefinedCandidate::objective)
      .def_readonly("gamma", &RefinedCandidate::gamma)
      .def_readonly("steps", &RefinedCandidate::steps)
      .def_readonly("panels", &RefinedCandidate::panels)
      .def_readonly("violation", &RefinedCandidate::violation)
      .def_readonly("limit_violation", &RefinedCandidate::limit_violation)
      .def_readonly("geometric_excess", &RefinedCandidate::geometric_excess)
      .def_readonly("limit_excess_factor", &RefinedCandidate::limit_excess_factor)
      .def_readonly("excess_beyond_certified", &RefinedCandidate::excess_beyond_certified)
      .def_readonly("least_possible_excess", &RefinedCandidate::least_possible_excess)
      .def_readonly("feasible", &RefinedCandidate::feasible)
      .def_readonly("seconds", &RefinedCandidate::seconds)
      .def_readonly("x", &RefinedCandidate::x);
  py::class_<AccuracyCheck>(m, "AccuracyCheck", "The best candidate measured by the reference integration")
      .def_readonly("checked", &AccuracyCheck::checked)
      .def_readonly("passed", &AccuracyCheck::passed)
      .def_readonly("rounds", &AccuracyCheck::rounds)
      .def_readonly("steps", &AccuracyCheck::steps)
      .def_readonly("panels", &AccuracyCheck::panels)
      .def_readonly("objective_discrete", &AccuracyCheck::objective_discrete)
      .def_readonly("objective_reference", &AccuracyCheck::objective_reference)
      .def_readonly("constraint_norm_reference", &AccuracyCheck::constraint_norm_reference)
      .def_readonly("windows", &AccuracyCheck::windows)
      .def_readonly("clearance_reference", &AccuracyCheck::clearance_reference,
                    "m, at 1 ms with the reference base pose; inf without a collision constraint");
  py::class_<LimitCertificate>(m, "LimitCertificate",
                               "Whether no motion keeps the limits, and per joint the factors every motion exceeds them by")
      .def_readonly("unattainable", &LimitCertificate::unattainable)
      .def_readonly("velocity_acceleration_excess", &LimitCertificate::velocity_acceleration_excess)
      .def_readonly("torque_excess", &LimitCertificate::torque_excess);
  py::class_<RefineReport>(m, "RefineReport", "The refine stage: verdict, winner, every candidate")
      .def_readonly("solver", &RefineReport::solver)
      .def_readonly("objective", &RefineReport::objective)
      .def_readonly("equality_constraints", &RefineReport::equality_constraints)
      .def_readonly("verdict", &RefineReport::verdict)
      .def_readonly("winner", &RefineReport::winner)
      .def_readonly("improved_on_search", &RefineReport::improved_on_search)
      .def_readonly("best", &RefineReport::best)
      .def_readonly("candidates", &RefineReport::candidates)
      .def_readonly("accuracy", &RefineReport::accuracy)
      .def_readonly("certificate", &RefineReport::certificate);
}

void bindMoreSections(py::module_& m) {
  py::class_<ReportIntegration>(m, "ReportIntegration", "The reported trajectory's integration and invariant drift")
      .def_readonly("integrator", &ReportIntegration::integrator)
      .def_readonly("rtol", &ReportIntegration::rtol)
      .def_readonly("atol", &ReportIntegration::atol)
      .def_readonly("system_com_drift_m", &ReportIntegration::system_com_drift_m)
      .def_readonly("quaternion_norm_drift", &ReportIntegration::quaternion_norm_drift);
  py::class_<JointTorqueReport>(m, "JointTorqueReport", "Peak and exact-peak joint torques, the energy balance")
      .def_readonly("model", &JointTorqueReport::model)
      .def_readonly("peak_abs_Nm", &JointTorqueReport::peak_abs_Nm)
      .def_readonly("peak_time_s", &JointTorqueReport::peak_time_s)
      .def_readonly("exact_peak_abs_Nm", &JointTorqueReport::exact_peak_abs_Nm)
      .def_readonly("exact_peak_time_s", &JointTorqueReport::exact_peak_time_s)
      .def_readonly("energy_balance_max_relative", &JointTorqueReport::energy_balance_max_relative)
      .def_readonly("respected", &JointTorqueReport::respected)
      .def_readonly("limit_Nm", &JointTorqueReport::limit_Nm)
      .def_readonly("margin_Nm", &JointTorqueReport::margin_Nm);
  py::class_<ClearanceReport>(m, "ClearanceReport", "A smallest distance, its pair and time")
      .def_readonly("distance_m", &ClearanceReport::distance_m)
      .def_readonly("pair", &ClearanceReport::pair)
      .def_readonly("time_s", &ClearanceReport::time_s);
  py::class_<CollisionReport>(m, "CollisionReport", "The 1 ms collision check of the plan and the straight line")
      .def_readonly("margin_m", &CollisionReport::margin_m)
      .def_readonly("pairs", &CollisionReport::pairs)
      .def_readonly("check_step_s", &CollisionReport::check_step_s)
      .def_readonly("minimum", &CollisionReport::minimum)
      .def_readonly("straight_line", &CollisionReport::straight_line)
      .def_readonly("respected", &CollisionReport::respected);
  py::class_<EndEffectorFinal>(m, "EndEffectorFinal", "The end effector at the end of a plan, inertial")
      .def_readonly("position_m", &EndEffectorFinal::position_m)
      .def_readonly("rpy_deg", &EndEffectorFinal::rpy_deg)
      .def_readonly("position_error_m", &EndEffectorFinal::position_error_m)
      .def_readonly("attitude_error_deg", &EndEffectorFinal::attitude_error_deg);
  py::class_<NaiveBaselineReport>(m, "NaiveBaselineReport", "The naive baseline of an end-effector case")
      .def_readonly("q_final_deg", &NaiveBaselineReport::q_final_deg)
      .def_readonly("final", &NaiveBaselineReport::final)
      .def_readonly("base_disturbance", &NaiveBaselineReport::base_disturbance)
      .def_readonly("gamma1", &NaiveBaselineReport::gamma1)
      .def_readonly("total", &NaiveBaselineReport::total)
      .def_readonly("limits_respected", &NaiveBaselineReport::limits_respected)
      .def_readonly("wall_time_s", &NaiveBaselineReport::wall_time_s);
  py::class_<EndEffectorReport>(m, "EndEffectorReport", "The end-effector target, where the plan ends, the baseline")
      .def_property_readonly(
          "target", [](const EndEffectorReport& e) { return toPython(e.target); },
          "The case's end_effector section as used (a dict: frame, target, constrain, ...)")
      .def_readonly("final", &EndEffectorReport::final)
      .def_readonly("ee_error_position_m", &EndEffectorReport::ee_error_position_m)
      .def_readonly("ee_error_attitude_deg", &EndEffectorReport::ee_error_attitude_deg)
      .def_readonly("naive", &EndEffectorReport::naive);
  py::class_<WallTimes>(m, "WallTimes", "Wall-clock seconds")
      .def_readonly("search", &WallTimes::search)
      .def_readonly("refine", &WallTimes::refine)
      .def_readonly("total", &WallTimes::total);
}

void bindSummary(py::module_& m) {
  py::class_<PlanSummary>(m, "PlanSummary", "summary.json as typed fields (aerom/planning/plan_report.hpp)")
      .def_readonly("case_name", &PlanSummary::case_name)
      .def_property_readonly(
          "inputs", [](const PlanSummary& s) { return toPython(s.inputs); },
          "The case as used, defaults filled in (a dict, as summary.json's inputs)")
      .def_readonly("T_s", &PlanSummary::T_s)
      .def_readonly("degree", &PlanSummary::degree)
      .def_readonly("formulation", &PlanSummary::formulation)
      .def_readonly("control_points_rad", &PlanSummary::control_points_rad)
      .def_readonly("q_final_deg", &PlanSummary::q_final_deg)
      .def_readonly("dq_deg", &PlanSummary::dq_deg)
      .def_readonly("qdot_final_deg_s", &PlanSummary::qdot_final_deg_s)
      .def_readonly("qddot_final_deg_s2", &PlanSummary::qddot_final_deg_s2)
      .def_property_readonly(
          "base_final", [](const PlanSummary& s) { return toPython(poseJson(s.base_final)); },
          "The final base pose, inertial: dict(position_m, quaternion_wxyz, rpy_deg, rotation_vector_rad)")
      .def_readonly("base_disturbance", &PlanSummary::base_disturbance)
      .def_readonly("base_final_to_desired", &PlanSummary::base_final_to_desired)
      .def_readonly("cost", &PlanSummary::cost)
      .def_readonly("cost_refine_discretization", &PlanSummary::cost_refine_discretization)
      .def_readonly("cost_search_discretization", &PlanSummary::cost_search_discretization)
      .def_readonly("limits", &PlanSummary::limits)
      .def_readonly("search", &PlanSummary::search)
      .def_readonly("refine", &PlanSummary::refine)
      .def_readonly("report_integration", &PlanSummary::report_integration)
      .def_readonly("joint_torques", &PlanSummary::joint_torques)
      .def_readonly("robot_warnings", &PlanSummary::robot_warnings)
      .def_readonly("case_warnings", &PlanSummary::case_warnings)
      .def_readonly("robot_file", &PlanSummary::robot_file)
      .def_readonly("end_effector_frame", &PlanSummary::end_effector_frame)
      .def_readonly("wall_time_s", &PlanSummary::wall_time_s)
      .def_readonly("collision", &PlanSummary::collision)
      .def_readonly("end_effector", &PlanSummary::end_effector)
      .def("to_json", &asDict<PlanSummary>, "summary.json's content, as a dict")
      .def("brief", &PlanSummary::brief, "The one line `aerom plan` prints")
      .def("infeasibility", &PlanSummary::infeasibility,
           "Why the plan is not feasible, '' where it is (`aerom plan --require-feasible`)");
}

}  // namespace

void bindPlanReport(py::module_& m) {
  bindCostReport(m);
  bindSections(m);
  bindMoreSections(m);
  bindSummary(m);
  py::class_<PlanResultForPython>(m, "PlanReport",
                                  "What Case.plan() returns: the typed summary, the reported trajectory and the logs")
      .def_property_readonly(
          "summary", [](const PlanResultForPython& r) -> const PlanSummary& { return r.report.summary; },
          py::return_value_policy::reference_internal, "The typed summary (summary.json: summary.to_json())")
      .def_property_readonly("control_points", [](const PlanResultForPython& r) { return r.report.trajectory.controlPoints(); })
      .def_property_readonly("t", [](const PlanResultForPython& r) { return timeVector(r.report.solution); })
      .def_property_readonly("pose", [](const PlanResultForPython& r) { return poseRows(r.report.solution); },
                             "Rows [qw qx qy qz px py pz] at t (CVODE Adams, rtol 1e-12)")
      .def_property_readonly(
          "convergence",
          [](const PlanResultForPython& r) {
            py::list out;
            for (const auto& h : r.report.convergence)
              out.append(py::dict(py::arg("iteration") = h.iteration, py::arg("best") = h.best, py::arg("mean") = h.mean,
                                  py::arg("diversity") = h.diversity, py::arg("evaluations") = h.evaluations));
            return out;
          },
          "The search's log, as convergence.csv holds it (a dict per iteration)")
      .def_property_readonly(
          "refine_convergence",
          [](const PlanResultForPython& r) {
            py::list out;
            for (const auto& h : r.report.refine_convergence)
              out.append(py::dict(py::arg("evaluation") = h.evaluation, py::arg("phase") = h.phase,
                                  py::arg("objective") = h.objective,
                                  py::arg("constraint_violation") = h.constraint_violation));
            return out;
          },
          "The refine winner's log, as refine_convergence.csv holds it (a dict per evaluation)")
      .def(
          "write",
          [](const PlanResultForPython& r, const std::string& dir) {
            py::gil_scoped_release release;
            writePlanFolder(r.planned_case, r.report, dir);
          },
          py::arg("dir"),
          "Write the plan folder, file for file as `aerom plan CASE --out DIR` writes it (scripts/plot_case.py and "
          "view_case.py read it); the folder is refused before anything is written, as by `aerom plan`");
}

}  // namespace python
}  // namespace aerom
