// Reads a local file the one safe way: a regular file only, its size capped before reading.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace skylane {

// Why a file was refused; the message of the error says it in words and names the file.
enum class FileReadProblem { kCannotOpen, kNotRegular, kTooLarge, kReadFailed };

class FileReadError : public std::runtime_error {
 public:
  FileReadError(FileReadProblem problem, const std::string& message)
      : std::runtime_error(message), problem_(problem) {}
  FileReadProblem problem() const { return problem_; }

 private:
  FileReadProblem problem_;
};

enum class FollowLinks { kYes, kNo };

// The whole file at `path`. It is opened without blocking (a FIFO does not wait for a writer)
// and refused unless fstat says it is a regular file (no FIFO, device, socket or directory:
// /dev/zero never streams into memory) of at most `max_bytes`, checked before reading. A file
// that shrinks while read is returned as read; one that grows is read up to its size at open.
// Throws FileReadError "PATH: cannot open WHAT (reason)", "PATH: WHAT is not a regular file",
// "PATH: WHAT is larger than N bytes (M)" or "PATH: cannot read WHAT (reason)". `what` names the
// kind of file ("map file", "weights file", ...). FollowLinks::kNo refuses a symlink as the last
// component (O_NOFOLLOW).
std::string ReadRegularFile(const std::string& path, uint64_t max_bytes, const std::string& what,
                            FollowLinks follow = FollowLinks::kYes);

}  // namespace skylane
