// Fuzz target: a DQN weights file (DeserializeNetwork). An accepted file re-serialises to the
// same bytes (the format is deterministic); a refused one throws naming the file.
#include <stdexcept>

#include "common/learn/dqn.h"
#include "fuzz/fuzz_check.h"

using skylane::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = skylane::fuzz::Text(data, size);
  std::string meta;
  try {
    const skylane::Mlp net = skylane::DeserializeNetwork(bytes, &meta, "fuzz.weights");
    Check(skylane::SerializeNetwork(net, meta) == bytes, "accepted weights re-serialise exactly");
  } catch (const std::runtime_error& e) {
    Check(skylane::fuzz::StartsWith(e.what(), "fuzz.weights: "), "a weights error names the file");
  }
  return 0;
}
