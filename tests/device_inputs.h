// A test helper: a loader given /dev/zero or a FIFO must refuse it at once (no read, no hang),
// naming the file.
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

namespace skylane::testing_support {

// Calls `load(path)` for /dev/zero and for a fresh FIFO named `fifo_name` in the test's temp
// folder; each call must throw std::runtime_error containing "PATH: <what> is not a regular file".
template <typename Load>
void ExpectDevicesAndFifosRefused(const std::string& fifo_name, const std::string& what,
                                  Load load) {
  const std::string fifo = ::testing::TempDir() + "/" + fifo_name;
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << fifo;
  for (const std::string& path : {std::string("/dev/zero"), fifo}) {
    try {
      load(path);
      ADD_FAILURE() << what << " " << path << " was read";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": " + what + " is not a regular file"),
                std::string::npos)
          << e.what();
    }
  }
  ::unlink(fifo.c_str());
}

}  // namespace skylane::testing_support
