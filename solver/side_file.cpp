// Replace by rename (see side_file.hpp).
#include "solver/side_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace fvpm {

namespace {

constexpr std::size_t kCopyBlock = 1 << 20;

// Closes the descriptor when it goes out of scope.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Copies all of `in` to `out` (kernel copy; a plain read/write loop where the file system has none).
// 0, or the errno of the failure.
int copy_all(int in, int out) {
  for (;;) {
    const ssize_t n = ::copy_file_range(in, nullptr, out, nullptr, kCopyBlock, 0);
    if (n == 0) return 0;
    if (n > 0) continue;
    if (errno == EINTR) continue;
    if (errno != EXDEV && errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP) return errno;
    break;  // fall back
  }
  std::vector<char> buf(kCopyBlock);
  for (;;) {
    const ssize_t n = ::read(in, buf.data(), buf.size());
    if (n == 0) return 0;
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    for (ssize_t done = 0; done < n;) {
      const ssize_t w = ::write(out, buf.data() + done, static_cast<std::size_t>(n - done));
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) return errno;
      done += w;
    }
  }
}

}  // namespace

SideFile::SideFile(std::string target) : target_(std::move(target)), side_(target_ + ".part") {}

void SideFile::fail(const std::string& what, int error) const {
  throw std::runtime_error(target_ + ": " + what + ": " + std::strerror(error) + " (" + target_ +
                           " is unchanged: it keeps every output completed before)");
}

void SideFile::prepare(std::uintmax_t reserve, bool copy_target) {
  discard();
  Fd out;
  out.fd = ::open(side_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (out.fd < 0) fail("cannot create the side copy " + side_ + " for the next write", errno);
  exists_ = true;
  off_t size = 0;
  if (copy_target) {
    Fd in;
    in.fd = ::open(target_.c_str(), O_RDONLY | O_CLOEXEC);
    if (in.fd < 0) {
      const int e = errno;
      discard();
      fail("cannot open it to copy it", e);
    }
    if (const int e = copy_all(in.fd, out.fd); e != 0) {
      discard();
      fail("cannot copy it to the side copy " + side_, e);
    }
    size = ::lseek(out.fd, 0, SEEK_END);
  }
  if (reserve > 0) {
    // Allocates the blocks (the file grows by `reserve`; posix_fallocate returns the error
    // instead of setting errno). HDF5 allocates from its own end of allocation, the old end, so
    // the session's writes land in the reserve, and it truncates the file to that end when it
    // closes it, which gives back what the session did not use.
    if (const int e = ::posix_fallocate(out.fd, size, static_cast<off_t>(reserve)); e != 0) {
      discard();
      fail("no room for the next output (" + std::to_string(reserve / 1024) + " KiB reserved beyond the " +
               std::to_string(size / 1024) + " KiB copy)",
           e);
    }
  }
  if (::close(out.fd) != 0) {
    const int e = errno;
    out.fd = -1;
    discard();
    fail("cannot write the side copy " + side_, e);
  }
  out.fd = -1;
}

void SideFile::publish() {
  if (!exists_) throw std::logic_error(target_ + ": no side copy to publish");
  if (::rename(side_.c_str(), target_.c_str()) != 0) {
    const int e = errno;
    discard();
    fail("cannot rename the side copy " + side_ + " over it", e);
  }
  exists_ = false;
}

void SideFile::discard() noexcept {
  if (exists_) ::unlink(side_.c_str());
  exists_ = false;
}

}  // namespace fvpm
