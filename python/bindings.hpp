// What the Python module's translation units share (aerom_python.cpp, plan_report_bindings.cpp).
#pragma once

#include <pybind11/pybind11.h>

#include "aerom/planning.hpp"

namespace aerom {
namespace python {

/// A JSON value as the Python object json.loads gives.
pybind11::object toPython(const nlohmann::json& j);
/// Rows [qw qx qy qz px py pz], one per sample of `sol`.
Eigen::MatrixXd poseRows(const BasePoseSolution& sol);
/// The sample times of `sol`.
Eigen::VectorXd timeVector(const BasePoseSolution& sol);

/// Case.plan()'s result: the report, and the case it was planned from (PlanReport.write needs it).
struct PlanResultForPython {
  PlanningCase planned_case;
  PlanReport report;
};

/// aerom.PlanReport, aerom.PlanSummary and the summary's section types.
void bindPlanReport(pybind11::module_& m);

}  // namespace python
}  // namespace aerom
