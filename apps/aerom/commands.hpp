// Subcommands of the aerom program. Each register function adds one or more subcommands whose
// callbacks throw on bad input (main prints the message and exits non-zero).
#pragma once
#include <CLI/CLI.hpp>

namespace aerom::app {
void registerRobotCommands(CLI::App& app);     // robot, base-twist
void registerSimulateCommand(CLI::App& app);   // simulate
void registerSearchBenchCommand(CLI::App& app);  // search-bench
void registerPlanCommands(CLI::App& app);        // plan, cost, check
void registerSensitivityCommand(CLI::App& app);  // sensitivity
}  // namespace aerom::app
