// Length-prefixed framing on a byte stream: a 4-byte big-endian length, then that many bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace skylane {

constexpr std::size_t kFrameHeaderSize = 4;
// 16 MiB: room for the learner's network weights in a PolicyUpdate.
constexpr uint32_t kDefaultMaxFrameSize = 16u << 20;

// Appends header + payload to `out`. Throws std::length_error when the payload does not fit the
// 32-bit length field.
void AppendFrame(std::string& out, std::string_view payload);
std::string EncodeFrame(std::string_view payload);

// Incremental decoder: feed any chunks of the stream, pop whole frames. Pure, no I/O.
// Once a header announces more than max_frame_size bytes the decoder is failed for good (the
// stream cannot be resynchronised) and reports kOversized on every later call.
class FrameDecoder {
 public:
  enum class Status { kNeedMore, kFrame, kOversized };

  explicit FrameDecoder(uint32_t max_frame_size = kDefaultMaxFrameSize);

  void Feed(const char* data, std::size_t size);
  void Feed(std::string_view bytes) { Feed(bytes.data(), bytes.size()); }
  // kFrame: `payload` holds the next frame. kNeedMore: wait for more bytes.
  Status Next(std::string& payload);

  bool failed() const { return failed_; }
  uint32_t bad_length() const { return bad_length_; }  // the announced length when failed
  uint32_t max_frame_size() const { return max_frame_size_; }
  // Bytes received but not yet returned as frames (a partial frame at the end of the stream).
  std::size_t buffered() const { return buffer_.size() - read_pos_; }
  // The announced payload length of the partial frame buffered, 0 before its header is complete.
  uint32_t pending_length() const;

 private:
  uint32_t max_frame_size_;
  std::string buffer_;
  std::size_t read_pos_ = 0;
  bool failed_ = false;
  uint32_t bad_length_ = 0;
};

}  // namespace skylane
