// Replace by rename: a file is never modified in place. A change is made on a side copy in the
// same folder ("<file>.part"), then renamed over the file in one step (rename(2) is atomic), so a
// process killed at any moment, or a write that fails (a full disk, a folder made read-only),
// leaves the file exactly as the last completed change left it. The run-file writer
// (solver/hdf5_writer.hpp) runs every write session of an output on such a copy.
//
// Errors throw std::runtime_error naming the file, what failed and the system's reason; the
// file itself is then unchanged and the side copy removed.
#pragma once

#include <cstdint>
#include <string>

namespace fvpm {

class SideFile {
 public:
  explicit SideFile(std::string target);
  SideFile(const SideFile&) = delete;
  SideFile& operator=(const SideFile&) = delete;
  ~SideFile() { discard(); }

  // The side copy's path: "<target>.part".
  const std::string& path() const { return side_; }
  const std::string& target() const { return target_; }

  // Copies the target (if it exists; else the side copy starts empty, for a file created on it),
  // then reserves `reserve` bytes beyond its end (posix_fallocate) so that the writes of the
  // session do not run into a full disk halfway; a disk without that much room fails here,
  // before anything is written. A stale side copy (from a killed process) is replaced.
  void prepare(std::uintmax_t reserve, bool copy_target);
  // Renames the side copy over the target: from now on the target is the new file.
  void publish();
  // Removes the side copy (if any); the target is untouched.
  void discard() noexcept;

 private:
  [[noreturn]] void fail(const std::string& what, int error) const;
  std::string target_, side_;
  bool exists_ = false;
};

}  // namespace fvpm
