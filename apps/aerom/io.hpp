// Input/output helpers of the aerom program: CSV, JSON files, atomic writes, number formatting.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/planning.hpp"

namespace aerom::app {


struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

/// Reads a numeric CSV with a header line; every cell must be a finite number.
CsvTable readCsv(const std::string& path);

/// Writes `content` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file and a failure leaves nothing behind.
void writeFileAtomic(const std::string& path, const std::string& content);

/// Writes several files into `dir` all-or-nothing: everything goes to a fresh temporary sibling
/// folder first; on success its files are moved into `dir` (created if missing).
class OutputDir {
 public:
  explicit OutputDir(std::string dir);
  ~OutputDir();
  void add(const std::string& name, std::string content);
  void commit();

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;
};

}  // namespace aerom::app
