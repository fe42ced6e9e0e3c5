#include "recording.h"

#include <zlib.h>

#include <stdexcept>

#include "common/core/file_read.h"

namespace skylane::drp {

namespace {

// The bytes of a gzip file (every member, as gzread reads them), at most kMaxDrpRecordingBytes;
// anything else is returned as it is.
std::string Gunzip(std::string data, const std::string& path) {
  if (data.size() < 2 || static_cast<unsigned char>(data[0]) != 0x1f ||
      static_cast<unsigned char>(data[1]) != 0x8b) {
    return data;
  }
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) throw std::runtime_error(path + ": cannot inflate");
  struct Ender {
    z_stream* z;
    ~Ender() { inflateEnd(z); }
  } ender{&z};
  std::string out;
  char buffer[1 << 16];
  z.next_in = reinterpret_cast<Bytef*>(data.data());
  z.avail_in = static_cast<uInt>(data.size());
  while (true) {
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    const int rc = inflate(&z, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) {
      throw std::runtime_error(path + ": read error: " + (z.msg ? z.msg : "corrupt gzip data"));
    }
    out.append(buffer, sizeof buffer - z.avail_out);
    if (out.size() > kMaxDrpRecordingBytes) {
      throw std::runtime_error(path + ": more than " + std::to_string(kMaxDrpRecordingBytes) +
                               " bytes once decompressed");
    }
    if (rc == Z_STREAM_END) {
      if (z.avail_in == 0) break;
      inflateReset(&z);  // the next gzip member
    } else if (z.avail_in == 0 && z.avail_out != 0) {
      throw std::runtime_error(path + ": read error: truncated gzip data");
    }
  }
  return out;
}

}  // namespace

std::vector<std::string> ReadJsonLines(const std::string& path) {
  // A gzip file is inflated in memory, a plain one read as it is: one reader for .jsonl and
  // .jsonl.gz.
  std::vector<std::string> lines;
  const std::string text = Gunzip(ReadRegularFile(path, kMaxDrpFileBytes, "recording"), path);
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
