// The I/O threads an in-process test server runs on: SKYLANE_TEST_IO_THREADS when set (1 = the
// single loop), else the daemon's default (the core count).
#pragma once

#include <cstdlib>
#include <string>

#include "server/event_loop.h"

namespace skylane::nettest {

inline unsigned TestIoThreads() {
  const char* v = std::getenv("SKYLANE_TEST_IO_THREADS");
  if (v != nullptr && *v != '\0') return server::IoThreads(static_cast<uint32_t>(std::stoul(v)));
  return server::IoThreads(0);
}

}  // namespace skylane::nettest
