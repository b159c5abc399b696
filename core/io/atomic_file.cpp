#include "core/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace pec {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, int err) {
  throw IoError("cannot write '" + path.string() + "': " + std::strerror(err));
}

// Closes and unlinks the temporary file, then throws with the errno of the step that failed
// (captured before cleanup, which may overwrite errno).
[[noreturn]] void fail_and_remove(const std::filesystem::path& path, const std::string& tmp, int fd,
                                  int err) {
  if (fd >= 0) ::close(fd);
  ::unlink(tmp.c_str());
  fail(path, err);
}

}  // namespace

void write_file_atomic(const std::filesystem::path& path, const std::string& contents) {
  const std::string tmp = path.string() + ".tmp";

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(path, errno);  // nothing was created, so nothing to remove

  const char* p = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    // Linux caps a single write at about 2 GiB; smaller chunks keep every call well inside it.
    const std::size_t chunk = std::min<std::size_t>(left, std::size_t{1} << 30);
    const ssize_t n = ::write(fd, p, chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_and_remove(path, tmp, fd, errno);
    }
    // A regular file only returns 0 for a non-empty request on a broken device; retrying
    // would spin forever.
    if (n == 0) fail_and_remove(path, tmp, fd, EIO);
    p += n;
    left -= static_cast<std::size_t>(n);
  }

  // Without fsync the rename can reach the disk before the data, and a crash would leave a
  // truncated file under the real name.
  while (::fsync(fd) != 0) {
    if (errno != EINTR) fail_and_remove(path, tmp, fd, errno);
  }

  // close is not retried on EINTR: on Linux the descriptor is released even then, and a retry
  // could close one another thread has just opened. Delayed write errors (NFS) surface here.
  if (::close(fd) != 0 && errno != EINTR) fail_and_remove(path, tmp, -1, errno);

  if (::rename(tmp.c_str(), path.c_str()) != 0) fail_and_remove(path, tmp, -1, errno);
}

}  // namespace pec
