#include "io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace aerom::app {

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

namespace {
// A cell as it can be shown in a message: control bytes (a NUL, a tab) as \xNN.
std::string printable(const std::string& cell) {
  std::string out;
  for (unsigned char ch : cell) {
    if (ch < 0x20 || ch == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", ch);
      out += buf;
    } else {
      out += static_cast<char>(ch);
    }
  }
  return out;
}
}  // namespace

CsvTable readCsv(const std::string& path) { return parseCsv(readTextFile(path), path); }

CsvTable parseCsv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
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
      // The whole cell must be the number (a NUL byte inside it would end c_str() early); an
      // underflow (ERANGE with a subnormal or zero result) is the correctly rounded value and is
      // accepted, an overflow gives inf and is refused as not finite.
      if (cells[c].empty() || end == s || end != s + cells[c].size() || !std::isfinite(v))
        throw InputError(path + ": line " + std::to_string(lineno) + ", column '" + t.header[c] +
                         "': not a finite number: '" + printable(cells[c]) + "'");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(lineno);
  }
  if (t.header.empty()) throw InputError(path + ": empty file (expected a header line)");
  return t;
}

}  // namespace aerom::app
