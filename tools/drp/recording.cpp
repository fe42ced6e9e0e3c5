#include "recording.h"

#include <zlib.h>

#include <stdexcept>

namespace skylane::drp {

std::vector<std::string> ReadJsonLines(const std::string& path) {
  // gzopen reads plain files as they are, so one reader serves .jsonl and .jsonl.gz.
  gzFile f = gzopen(path.c_str(), "rb");
  if (f == nullptr) throw std::runtime_error(path + ": cannot open");
  std::vector<std::string> lines;
  std::string text;
  char buffer[1 << 16];
  while (true) {
    const int got = gzread(f, buffer, sizeof buffer);
    if (got < 0) {
      int code = 0;
      const std::string why = gzerror(f, &code);
      gzclose(f);
      throw std::runtime_error(path + ": read error: " + why);
    }
    if (got == 0) break;
    text.append(buffer, got);
  }
  gzclose(f);
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
    begin = end + 1;
  }
  return lines;
}

std::vector<NodeId> NodeIds(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) throw std::runtime_error(where + ": expected an array of node ids");
  std::vector<NodeId> out;
  for (const auto& v : j) {
    if (!v.is_number_integer()) throw std::runtime_error(where + ": not a node id: " + v.dump());
    out.push_back(v.get<NodeId>());
  }
  return out;
}

}  // namespace skylane::drp
