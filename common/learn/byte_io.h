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
    Need(n);  // bounded by the input's own length before anything is allocated
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  template <typename T>
  void GetArray(T* data, size_t n) {
    NeedCount(n, sizeof(T), "array");
    if (n == 0) return;  // data may be null for an empty array; memcpy(nullptr, ..., 0) is UB
    std::memcpy(data, in_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  // Fails unless `count` items of at least `item_bytes` bytes each can still follow: call it
  // with a count read from the input before allocating room for that many items.
  void NeedCount(uint64_t count, size_t item_bytes, const std::string& what) const {
    if (item_bytes == 0 || count > (in_.size() - pos_) / item_bytes) {
      Fail(what + " declares " + std::to_string(count) + " entries of " +
           std::to_string(item_bytes) + " bytes but only " + std::to_string(in_.size() - pos_) +
           " bytes remain");
    }
  }
  size_t remaining() const { return in_.size() - pos_; }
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

constexpr uint64_t kFnv1aOffsetBasis = 14695981039346656037ULL;
constexpr uint64_t kFnv1aPrime = 1099511628211ULL;
// What weights format version 1 used by mistake (the offset basis with its last digit missing);
// kept only so that a version-1 file can be recognised and refused with a clear message.
constexpr uint64_t kLegacyFnvOffsetBasis = 1469598103934665603ULL;

// FNV-1a 64-bit checksum of a byte range (FNV-1a 64 of "a" is 0xaf63dc4c8601ec8c).
inline uint64_t Fnv1a(const char* data, size_t n, uint64_t basis = kFnv1aOffsetBasis) {
  uint64_t h = basis;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= kFnv1aPrime;
  }
  return h;
}

}  // namespace skylane
