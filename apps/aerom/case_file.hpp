// Case files (YAML): one documented schema (docs/case-files.md) for `aerom plan` and `aerom cost`.
// Every field is validated; errors name the file and the field.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "aerom/refine.hpp"

namespace aerom::app {

struct CaseFile {
  std::string path, name, robot_path;
  std::unique_ptr<RobotModel> robot;
  std::vector<std::string> robot_warnings;
  std::unique_ptr<PlanningProblem> problem;         // search problem
  std::unique_ptr<PlanningProblem> refine_problem;  // finer discretization for refine and reports
  PlanOptions options;
  nlohmann::json echo;  // the inputs, as read (after defaults), for summary.json
};

/// robot_override: a URDF used instead of the case's `robot` field (empty: the case's).
CaseFile readCaseFile(const std::string& path, const std::string& robot_override = "");

}  // namespace aerom::app
