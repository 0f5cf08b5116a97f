// The atomic output set (aerom/planning/output_dir.hpp).
#include "aerom/planning/output_dir.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "aerom/planning.hpp"

namespace aerom {
namespace fs = std::filesystem;

void writeFileAtomic(const std::string& path, const std::string& content) {
  const fs::path target(path);
  std::error_code exists_ec;
  if (target.filename().empty() || fs::is_directory(target, exists_ec))
    throw InputError(path + ": is a folder; give a file's name");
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
    const std::string why = ec.message();  // before the clean-up, whose own code would replace it
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError(path + ": cannot move into place: " + why);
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

// The output folder as a path without a trailing separator ("out/" -> "out"). The root ("/", whose
// parent is itself, which the loop took forever to strip) and an empty path are no folder aerom
// can replace.
static fs::path outputFolder(const std::string& given) {
  if (given.empty()) throw InputError("the output folder is an empty path");
  fs::path dir(given);
  while (!dir.empty() && dir.filename().empty() && dir.parent_path() != dir) dir = dir.parent_path();
  if (dir.empty() || dir.filename().empty())
    throw InputError(given + ": not a usable output folder (the root; give a folder's name)");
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
      const std::string why = std::strerror(errno);  // before the clean-up, which may set errno
      cleanup();
      throw InputError((dir / name).string() + ": write failed: " + why);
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

}  // namespace aerom
