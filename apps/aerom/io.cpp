#include "io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <fcntl.h>
#include <sys/file.h>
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

namespace {

constexpr const char* kMarker = ".aerom-output";

// Whether `dir` may be replaced: missing, empty, or marked as an aerom output folder, and not a
// symbolic link (the exchange would replace the link by a folder and leave its target as it was:
// a live link kept the old results there; a dangling one failed with "Not a directory").
void checkReplaceable(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(dir, ec))) {
    const fs::path target = fs::read_symlink(dir, ec);
    throw InputError(dir.string() + ": is a symbolic link (to " + target.string() +
                     "); give the folder itself as --out: an output set replaces its folder, not a link's target");
  }
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": exists and is not a folder");
  if (fs::is_empty(dir, ec) || fs::exists(dir / kMarker, ec)) return;
  throw InputError(dir.string() + ": exists and is not an aerom output folder (no " + kMarker +
                   "); refusing to replace it: give a new or empty --out");
}

// An exclusive flock on `path` (created if missing) for the lifetime of the object: concurrent
// runs into one --out commit one after another. The lock file stays (removing it would let a
// third run lock a new file while a second still holds the old one).
class FolderLock {
 public:
  explicit FolderLock(const fs::path& path) : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0) throw InputError(path.string() + ": cannot open the output lock: " + std::strerror(errno));
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd_);
      throw InputError(path.string() + ": cannot lock: " + why);
    }
  }
  ~FolderLock() { ::close(fd_); }  // closing releases the lock
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_;
};

}  // namespace

// The output folder as a path without a trailing separator ("out/" -> "out").
static fs::path outputFolder(const std::string& given) {
  fs::path dir(given);
  while (!dir.empty() && dir.filename().empty()) dir = dir.parent_path();
  if (dir.empty()) throw InputError(given + ": not a usable output folder");
  return dir;
}

void OutputDir::check() const { checkReplaceable(outputFolder(dir_)); }

void OutputDir::commit() {
  const fs::path dir = outputFolder(dir_);
  checkReplaceable(dir);
  std::error_code ec;
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent.string() + ": cannot create: " + ec.message());
  const std::string hidden = "." + dir.filename().string();
  const FolderLock lock(parent / (hidden + ".lock"));
  // Under the lock no other run is between creating its staging folder and the exchange, so a
  // staging folder found now was left by a run that was killed: removed.
  for (const auto& entry : fs::directory_iterator(parent, ec))
    if (entry.path().filename().string().rfind(hidden + ".tmp.", 0) == 0) fs::remove_all(entry.path(), ec);
  checkReplaceable(dir);  // again, under the lock
  const fs::path stage = parent / (hidden + ".tmp." + std::to_string(::getpid()));
  fs::remove_all(stage, ec);
  fs::create_directory(stage, ec);
  if (ec) throw InputError(stage.string() + ": cannot create: " + ec.message());
  auto cleanup = [&] { fs::remove_all(stage, ec); };
  std::vector<std::pair<std::string, std::string>> files = files_;
  files.emplace_back(kMarker, "written by aerom; the whole folder is replaced by the next run into it\n");
  for (const auto& [name, content] : files) {
    std::ofstream out(stage / name, std::ios::binary | std::ios::trunc);
    out << content;
    out.close();
    if (!out) {
      cleanup();
      throw InputError((dir / name).string() + ": write failed: " + std::strerror(errno));
    }
  }
  if (!fs::exists(dir, ec)) {
    if (::rename(stage.c_str(), dir.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      cleanup();
      throw InputError(dir.string() + ": cannot move into place: " + why);
    }
    return;
  }
  checkReplaceable(dir);  // again, just before the exchange
  if (::renameat2(AT_FDCWD, stage.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) != 0) {
    const std::string why = std::strerror(errno);
    cleanup();
    throw InputError(dir.string() + ": cannot exchange with the new output: " + why);
  }
  cleanup();  // the previous set, now at the staging path
}

}  // namespace aerom::app
