// Fuzz target: the server's JSON config (ParseServerConfig); a refused one names the file.
#include "server/server_config.h"

#include <stdexcept>

#include "fuzz/fuzz_check.h"

using skylane::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    (void)skylane::server::ParseServerConfig(skylane::fuzz::Text(data, size), "fuzz.json");
  } catch (const std::runtime_error& e) {
    Check(skylane::fuzz::StartsWith(e.what(), "fuzz.json"), "a config error names the file");
  }
  return 0;
}
