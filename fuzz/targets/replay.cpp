// Fuzz target: the replay memory of a checkpoint (ReplayMemory::Deserialize). An accepted buffer
// re-serialises to the same bytes.
#include <stdexcept>

#include "common/learn/replay_memory.h"
#include "fuzz/fuzz_check.h"

using skylane::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = skylane::fuzz::Text(data, size);
  try {
    const skylane::ReplayMemory m = skylane::ReplayMemory::Deserialize(bytes);
    Check(m.size() <= m.capacity(), "size within capacity");
    Check(m.Serialize() == bytes, "an accepted replay memory re-serialises exactly");
  } catch (const std::runtime_error& e) {
    Check(skylane::fuzz::StartsWith(e.what(), "replay memory: "), "the error names the buffer");
  }
  return 0;
}
