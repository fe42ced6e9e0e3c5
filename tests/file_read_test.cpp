// ReadRegularFile, the one way local loaders read files: a regular file only (no FIFO, device or
// directory, and no wait on a FIFO), its size capped before reading, errors naming file and why.
#include "common/core/file_read.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace skylane {
namespace {

namespace fs = std::filesystem;

std::string Dir() {
  const std::string d = ::testing::TempDir() + "/file_read_test";
  fs::create_directories(d);
  return d;
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = Dir() + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

// The problem and message of the refusal, or a test failure when the file was read.
FileReadError Refusal(const std::string& path, uint64_t max_bytes,
                      FollowLinks follow = FollowLinks::kYes) {
  try {
    ReadRegularFile(path, max_bytes, "test file", follow);
  } catch (const FileReadError& e) {
    return e;
  }
  ADD_FAILURE() << path << " was read";
  return FileReadError(FileReadProblem::kReadFailed, "");
}

void ExpectMessage(const FileReadError& e, const std::string& part) {
  EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
}

TEST(FileRead, ReadsARegularFileWholeUpToTheCap) {
  const std::string text = std::string("{\"a\":1}\n") + std::string(5000, 'x') + '\0' + "end";
  const std::string path = Write("plain.txt", text);
  EXPECT_EQ(ReadRegularFile(path, text.size(), "test file"), text);
  EXPECT_EQ(ReadRegularFile(Write("empty.txt", ""), 0, "test file"), "");
}

TEST(FileRead, RefusesAFileLargerThanTheCapBeforeReading) {
  const std::string path = Write("big.txt", std::string(1001, 'x'));
  const FileReadError e = Refusal(path, 1000);
  EXPECT_EQ(e.problem(), FileReadProblem::kTooLarge);
  ExpectMessage(e, path + ": test file is larger than 1000 bytes (1001)");
}

TEST(FileRead, RefusesDevicesWithoutReadingThem) {
  // /dev/zero streams for ever: read as a stream it grows memory until something gives.
  for (const std::string dev : {"/dev/zero", "/dev/urandom", "/dev/null"}) {
    const FileReadError e = Refusal(dev, uint64_t{1} << 40);
    EXPECT_EQ(e.problem(), FileReadProblem::kNotRegular) << dev;
    ExpectMessage(e, dev + ": test file is not a regular file");
  }
}

TEST(FileRead, RefusesAFifoWithoutWaitingForAWriter) {
  const std::string path = Dir() + "/fifo";
  ::unlink(path.c_str());
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  // A blocking open would wait here for ever (no writer); ctest's timeout would end the test.
  const FileReadError e = Refusal(path, 1 << 20);
  EXPECT_EQ(e.problem(), FileReadProblem::kNotRegular);
  ExpectMessage(e, path + ": test file is not a regular file");
  ::unlink(path.c_str());
}

TEST(FileRead, RefusesADirectoryAndNamesAMissingFile) {
  EXPECT_EQ(Refusal(Dir(), 1 << 20).problem(), FileReadProblem::kNotRegular);
  const FileReadError e = Refusal(Dir() + "/missing.json", 1 << 20);
  EXPECT_EQ(e.problem(), FileReadProblem::kCannotOpen);
  ExpectMessage(e, Dir() + "/missing.json: cannot open test file (No such file or directory)");
}

TEST(FileRead, FollowsASymlinkUnlessToldNotTo) {
  const std::string target = Write("target.txt", "hello");
  const std::string link = Dir() + "/link.txt";
  fs::remove(link);
  fs::create_symlink(target, link);
  EXPECT_EQ(ReadRegularFile(link, 100, "test file"), "hello");
  EXPECT_EQ(Refusal(link, 100, FollowLinks::kNo).problem(), FileReadProblem::kCannotOpen);
}

}  // namespace
}  // namespace skylane
