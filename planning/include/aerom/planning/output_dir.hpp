// aerom/planning/output_dir.hpp: writing results so that a reader never sees half of them. Used by
// every `aerom` command that writes files and by the Python module (PlanReport.write).
// Errors are InputError (planning.hpp) naming the path and the reason.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace aerom {

/// Writes `content` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file and a failure leaves nothing behind.
void writeFileAtomic(const std::string& path, const std::string& content);

/// Writes an output set into `dir` as one unit: the files are written into a fresh temporary
/// sibling folder, which then takes the place of `dir` in one atomic exchange (renameat2
/// RENAME_EXCHANGE); the previous set is removed after. A reader, a crash or a concurrent run
/// therefore sees either the old set or the new one, never a mix, and no stale file of an
/// earlier run stays. `dir` must be missing, empty, or an earlier aerom output folder (it carries
/// the marker file `.aerom-output`): any other folder is refused, never replaced. Commits into
/// one `dir` are serialized by an exclusive flock on `.NAME.lock` beside it, and under that lock
/// staging folders of killed runs (`.NAME.tmp.PID`) are removed. A symbolic link as `dir` is
/// refused (the exchange would replace the link, not its target).
class OutputDir {
 public:
  explicit OutputDir(std::string dir);
  ~OutputDir();
  void add(const std::string& name, std::string content);
  /// The checks commit() makes on `dir` (refused folders, symbolic links), for a command to make
  /// before its work; commit() makes them again under the lock.
  void check() const;
  void commit();

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;
};

}  // namespace aerom
