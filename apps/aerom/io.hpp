// Input/output helpers of the aerom program: CSV files; the atomic writes are the planning layer's.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "aerom/planning.hpp"
#include "aerom/planning/output_dir.hpp"

namespace aerom::app {


struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;  // the file's line number (from 1) of each row, blank lines counted
};

/// Reads a numeric CSV with a header line; every cell must be a finite number.
CsvTable readCsv(const std::string& path);
/// The same on text in memory; `path` names it in errors.
CsvTable parseCsv(const std::string& text, const std::string& path);

/// `--lock JOINT` (repeatable) on a command that loads a URDF: RobotLoadOptions::locked_joints.
inline void addLockOption(CLI::App* command, std::vector<std::string>& lock) {
  command->add_option("--lock", lock,
                      "a URDF joint held fixed at zero, such as a rotor's or a finger's (repeatable; urdf.hpp)");
}
inline RobotLoadOptions lockedOptions(const std::vector<std::string>& lock) {
  RobotLoadOptions o;
  o.locked_joints = lock;
  return o;
}

// The atomic writers live in the planning layer (aerom/planning/output_dir.hpp), shared with
// the Python module.
using aerom::OutputDir;
using aerom::writeFileAtomic;

}  // namespace aerom::app
