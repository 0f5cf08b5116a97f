// Subcommands of the aerom program. Each register function adds one or more subcommands whose
// callbacks throw on bad input (main prints the message and exits non-zero).
#pragma once
#include <CLI/CLI.hpp>
#include <stdexcept>

namespace aerom::app {
// A command's result that no script should take as good, its files written for inspection (`plan
// --require-feasible` on a plan over the limits): main prints it and exits with kExitNotFeasible.
class NotFeasibleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
constexpr int kExitNotFeasible = 3;
void registerRobotCommands(CLI::App& app);     // robot, base-twist
void registerSimulateCommand(CLI::App& app);   // simulate
void registerSearchBenchCommand(CLI::App& app);  // search-bench
void registerPlanCommands(CLI::App& app);        // plan, cost, check
void registerSensitivityCommand(CLI::App& app);  // sensitivity
}  // namespace aerom::app
