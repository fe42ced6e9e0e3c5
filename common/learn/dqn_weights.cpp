#include "common/learn/dqn_weights.h"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "common/core/file_read.h"

namespace skylane {

std::string ReadWeightsFile(const std::string& path, uint64_t max_bytes) {
  return ReadRegularFile(path, max_bytes, "weights file");
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error(path + ": cannot rename " + tmp + " into place");
  }
}

}  // namespace skylane
