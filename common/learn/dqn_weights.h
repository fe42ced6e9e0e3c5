// Weights files on disk: their size limits, the bounded reader and the atomic writer.
#pragma once

#include <cstdint>
#include <string>

namespace skylane {

// A weights file larger than this is refused before it is read; a training checkpoint (weights,
// optimiser state and replay memory) larger than kMaxCheckpointFileBytes.
constexpr uint64_t kMaxWeightsFileBytes = uint64_t{256} << 20;
constexpr uint64_t kMaxCheckpointFileBytes = uint64_t{4} << 30;

// Reads a weights (or checkpoint) file through ReadRegularFile: a regular file of at most
// max_bytes; throws std::runtime_error naming the file when it is missing, not a regular file or
// too large.
std::string ReadWeightsFile(const std::string& path, uint64_t max_bytes = kMaxWeightsFileBytes);
// Writes bytes to `path` atomically (temporary file in the same folder, then rename).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace skylane
