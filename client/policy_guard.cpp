#include "client/policy_guard.h"

#include <cstring>

namespace skylane::client {
namespace {

// Little-endian fixed-width reads with bounds checks (the weights format's own byte order).
class Reader {
 public:
  explicit Reader(std::string_view data) : data_(data) {}
  template <typename T>
  bool Get(T* out) {
    if (data_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(out, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool Skip(uint64_t n) {
    if (data_.size() - pos_ < n) return false;
    pos_ += n;
    return true;
  }
  uint64_t remaining() const { return data_.size() - pos_; }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
};

constexpr char kDqnMagic[8] = {'S', 'K', 'Y', 'D', 'Q', 'N', '0', '1'};
constexpr uint32_t kMaxLayers = 64;

std::optional<std::string> CheckDqnV1(std::string_view data) {
  Reader r(data);
  char magic[8];
  for (char& c : magic) {
    if (!r.Get(&c)) return "shorter than the weights header";
  }
  if (std::memcmp(magic, kDqnMagic, 8) != 0) return "not skylane DQN weights (bad magic)";
  uint32_t version = 0;
  if (!r.Get(&version)) return "shorter than the weights header";
  // Versions 1 and 2 share this layout (2 fixed the checksum's FNV offset basis); another
  // layout: the registry decides.
  if (version != 1 && version != 2) return std::nullopt;
  uint64_t meta = 0;
  if (!r.Get(&meta) || !r.Skip(meta)) return "metadata longer than the payload";
  uint32_t layers = 0;
  if (!r.Get(&layers) || layers < 2 || layers > kMaxLayers) return "bad layer count";
  uint64_t params = 0;
  int32_t prev = 0;
  for (uint32_t i = 0; i < layers; ++i) {
    int32_t size = 0;
    if (!r.Get(&size) || size <= 0) return "bad layer size";
    if (i > 0) {
      params += static_cast<uint64_t>(prev) * static_cast<uint64_t>(size) + size;
      // Stop before overflowing: anything above the payload is refused anyway.
      if (params * 4 > data.size()) {
        return "layer sizes declare more than the " + std::to_string(data.size()) +
               "-byte payload holds";
      }
    }
    prev = size;
  }
  const uint64_t expected = params * 4 + sizeof(uint64_t);  // float32 weights + checksum
  if (r.remaining() != expected) {
    return "layer sizes declare " + std::to_string(expected) + " bytes of weights and checksum, " +
           "the payload has " + std::to_string(r.remaining());
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> CheckPolicyUpdate(const std::string& format, std::string_view data,
                                             uint64_t max_bytes) {
  if (data.size() > max_bytes) {
    return "a policy update of " + std::to_string(data.size()) + " bytes exceeds the limit of " +
           std::to_string(max_bytes);
  }
  if (format == "skylane.dqn.v1") return CheckDqnV1(data);
  return std::nullopt;
}

std::string PrintableText(std::string_view text, std::size_t max_bytes) {
  std::string out;
  out.reserve(std::min(text.size(), max_bytes));
  for (char c : text) {
    if (out.size() >= max_bytes) break;
    const auto u = static_cast<unsigned char>(c);
    out.push_back(u >= 0x20 && u < 0x7f ? c : '?');
  }
  return out;
}

}  // namespace skylane::client
