#include "io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace aerom::app {
namespace fs = std::filesystem;

static std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

CsvTable readCsv(const std::string& path) {
  std::istringstream in(readTextFile(path));
  CsvTable t;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto cells = splitCsvLine(line);
    if (t.header.empty()) {
      t.header = cells;
      continue;
    }
    if (cells.size() != t.header.size())
      throw InputError(path + ": line " + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                       " values, header has " + std::to_string(t.header.size()));
    std::vector<double> row;
    for (size_t c = 0; c < cells.size(); ++c) {
      const char* s = cells[c].c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(s, &end);
      if (cells[c].empty() || end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        throw InputError(path + ": line " + std::to_string(lineno) + ", column '" + t.header[c] +
                         "': not a finite number: '" + cells[c] + "'");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
  }
  if (t.header.empty()) throw InputError(path + ": empty file (expected a header line)");
  return t;
}

void writeFileAtomic(const std::string& path, const std::string& content) {
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / (target.filename().string() + ".tmp." + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write: " + std::strerror(errno));
    out << content;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(path + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(path + ": cannot move into place: " + ec.message());
  }
}

OutputDir::OutputDir(std::string dir) : dir_(std::move(dir)) {}
OutputDir::~OutputDir() = default;

void OutputDir::add(const std::string& name, std::string content) { files_.emplace_back(name, std::move(content)); }

void OutputDir::commit() {
  const fs::path dir(dir_);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir_ + ": cannot create output folder: " + ec.message());
  // Stage every file first (name.tmp.PID), then rename them all: a failure while staging leaves
  // no output file behind.
  std::vector<std::pair<fs::path, fs::path>> staged;
  auto cleanup = [&] {
    for (auto& s : staged) fs::remove(s.first, ec);
  };
  for (const auto& [name, content] : files_) {
    const fs::path target = dir / name;
    const fs::path tmp = dir / (name + ".tmp." + std::to_string(::getpid()));
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      cleanup();
      throw InputError(target.string() + ": cannot write: " + std::strerror(errno));
    }
    out << content;
    out.close();
    staged.emplace_back(tmp, target);
    if (!out) {
      cleanup();
      throw InputError(target.string() + ": write failed");
    }
  }
  for (auto& [tmp, target] : staged) {
    fs::rename(tmp, target, ec);
    if (ec) {
      cleanup();
      throw InputError(target.string() + ": cannot move into place: " + ec.message());
    }
  }
}

}  // namespace aerom::app
