// One writer per output file: an exclusive flock(2) on a hidden lock file beside it
// (DIR/.NAME.h5.lock), held by `fvpm run` and `fvpm resume` for the whole run. A second process
// told to write the same file is refused (exit 2) instead of both writing. The kernel releases the
// lock when the holder exits, however it exits (a killed run leaves no stale lock, at most the
// hidden file, which the next run reuses).
#pragma once

#include <stdexcept>
#include <string>

namespace fvpm {

// Another process holds the lock (bad input: the message names the file and, if known, its pid).
struct OutputLocked : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class OutputLock {
 public:
  // Takes the lock of `output` or throws OutputLocked (another holder) or std::runtime_error (the
  // lock file cannot be created, e.g. an unwritable or missing folder). Never waits.
  explicit OutputLock(const std::string& output);
  ~OutputLock();  // removes the lock file, then releases the lock
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  static std::string lock_path(const std::string& output);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace fvpm
