#include "app/output_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace fvpm {

namespace {

// The pid the holder wrote into the lock file ("" if none yet).
std::string holder_pid(int fd) {
  char buf[32] = {0};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.find_first_not_of("0123456789") == std::string::npos ? s : "";
}

std::string system_error(const std::string& what) { return what + ": " + std::strerror(errno); }

}  // namespace

std::string OutputLock::lock_path(const std::string& output) {
  const std::filesystem::path p(output);
  std::string name = ".";  // appended, not "." + ...: GCC 12 warns (-Wrestrict) on that falsely
  name += p.filename().string();
  name += ".lock";
  return (p.parent_path() / name).string();
}

OutputLock::OutputLock(const std::string& output) : path_(lock_path(output)) {
  for (;;) {
    fd_ = open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error(system_error("cannot create the lock file " + path_ + " of " + output));
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string pid = err == EWOULDBLOCK ? holder_pid(fd_) : "";
      close(fd_);
      fd_ = -1;
      if (err != EWOULDBLOCK) {
        errno = err;
        throw std::runtime_error(system_error("cannot lock " + path_));
      }
      throw OutputLocked(output + ": another fvpm process" + (pid.empty() ? "" : " (pid " + pid + ")") +
                         " is writing this file (lock " + path_ + "); wait for it to end or choose another --out");
    }
    // The holder before us removes the file before it releases the lock: if we locked a file that
    // is no longer at the path, a third process may hold a new one there, so start again.
    struct stat mine {}, there {};
    if (fstat(fd_, &mine) == 0 && stat(path_.c_str(), &there) == 0 && mine.st_ino == there.st_ino &&
        mine.st_dev == there.st_dev)
      break;
    close(fd_);
    fd_ = -1;
  }
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(fd_, 0) != 0 || pwrite(fd_, pid.data(), pid.size(), 0) != ssize_t(pid.size())) {
    // The pid is only for the message of a refused second writer; the lock itself holds.
  }
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  unlink(path_.c_str());
  close(fd_);
}

}  // namespace fvpm
