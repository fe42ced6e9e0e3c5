// Little-endian byte writer/reader for the learner's versioned binary formats (weights,
// checkpoints).
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace skylane {

class ByteWriter {
 public:
  template <typename T>
  void Put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    char buf[sizeof(T)];
    std::memcpy(buf, &v, sizeof(T));  // the project targets little-endian hosts (x86-64, arm64)
    out_.append(buf, sizeof(T));
  }
  void PutBytes(const std::string& s) {
    Put<uint64_t>(s.size());
    out_.append(s);
  }
  template <typename T>
  void PutArray(const T* data, size_t n) {
    out_.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  }
  const std::string& str() const { return out_; }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  ByteReader(const std::string& in, std::string what) : in_(in), what_(std::move(what)) {}
  template <typename T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string GetBytes() {
    const uint64_t n = Get<uint64_t>();
    Need(n);
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  template <typename T>
  void GetArray(T* data, size_t n) {
    Need(n * sizeof(T));
    std::memcpy(data, in_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  size_t pos() const { return pos_; }
  bool AtEnd() const { return pos_ == in_.size(); }
  [[noreturn]] void Fail(const std::string& msg) const {
    throw std::runtime_error(what_ + ": " + msg + " (at byte " + std::to_string(pos_) + ")");
  }

 private:
  void Need(uint64_t n) const {
    if (n > in_.size() - pos_) Fail("truncated: need " + std::to_string(n) + " more bytes");
  }
  const std::string& in_;
  std::string what_;
  size_t pos_ = 0;
};

// FNV-1a 64-bit checksum of a byte range.
inline uint64_t Fnv1a(const char* data, size_t n) {
  uint64_t h = 1469598103934665603ULL;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace skylane
