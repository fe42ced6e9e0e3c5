#include "common/core/file_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace skylane {
namespace {

struct FdCloser {
  int fd;
  ~FdCloser() { ::close(fd); }
};

}  // namespace

std::string ReadRegularFile(const std::string& path, uint64_t max_bytes, const std::string& what,
                            FollowLinks follow) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer (it is refused by fstat right after).
  const int flags =
      O_RDONLY | O_NONBLOCK | O_CLOEXEC | (follow == FollowLinks::kNo ? O_NOFOLLOW : 0);
  int fd = -1;
  do {
    fd = ::open(path.c_str(), flags);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    throw FileReadError(FileReadProblem::kCannotOpen,
                        path + ": cannot open " + what + " (" + std::strerror(errno) + ")");
  }
  const FdCloser closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    throw FileReadError(FileReadProblem::kNotRegular,
                        path + ": " + what + " is not a regular file");
  }
  const auto size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    throw FileReadError(FileReadProblem::kTooLarge, path + ": " + what + " is larger than " +
                                                        std::to_string(max_bytes) + " bytes (" +
                                                        std::to_string(size) + ")");
  }
  std::string text(static_cast<std::size_t>(size), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      throw FileReadError(FileReadProblem::kReadFailed,
                          path + ": cannot read " + what + " (" + std::strerror(errno) + ")");
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);
  return text;
}

}  // namespace skylane
