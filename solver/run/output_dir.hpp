#pragma once
// The output directory of `solver run` and `solver resume` (docs/reliability.md,
// "The output directory"): one run at a time, and no file in it that belongs to another
// case left beside the results of this one.
//
// - A lock, `flock` on <out>/.lock, held from before the case is read to the end of the
//   run: a second run or resume into the directory is refused at once (exit 2) with the
//   holder's pid, and touches nothing. The lock dies with its process, so a killed run
//   leaves no stale lock; the .lock file itself stays (removing it would race with a
//   process that has just opened it).
// - A new run into a directory that holds a checkpoint (checkpoint.h5, last_good.h5) of
//   another case refuses unless told to overwrite: `solver resume` would otherwise
//   replace the new results with the old case's. A checkpoint of the same case (the same
//   resolved case file) is removed: the new run supersedes it.
// - `solver resume` checks that results.h5 in the directory, if any, is of the case of
//   the checkpoint it would continue, for the same reason.
#include <filesystem>
#include <string>

namespace fdem {

class OutputLock {
public:
  // Creates the directory if needed; InputError (with the system's reason) if it cannot,
  // or if another process holds the lock (naming its pid). Removes the temporaries of
  // dead processes (atomic_file.hpp) once the lock is held.
  explicit OutputLock(const std::filesystem::path& dir);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

private:
  int fd_ = -1;
};

// For a new run of the case `config` (resolved YAML): InputError if a checkpoint in `dir`
// is of another case (or unreadable) and `overwrite` is false; otherwise such
// checkpoints are removed.
void clear_stale_checkpoints(const std::filesystem::path& dir, const std::string& config,
                             bool overwrite);

// For a resume of the checkpoint `checkpoint` of case `config` into `dir`: InputError if
// dir/results.h5 exists and is of another case (or unreadable), unless `overwrite`.
void check_results_belong(const std::filesystem::path& dir, const std::filesystem::path& checkpoint,
                          const std::string& config, bool overwrite);

} // namespace fdem
