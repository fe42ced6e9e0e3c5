#include "proto/frame_codec.h"

#include <limits>
#include <stdexcept>

namespace skylane {

void AppendFrame(std::string& out, std::string_view payload) {
  if (payload.size() > std::numeric_limits<uint32_t>::max()) {
    throw std::length_error("frame payload of " + std::to_string(payload.size()) +
                            " bytes does not fit a 32-bit length prefix");
  }
  const auto n = static_cast<uint32_t>(payload.size());
  out.push_back(static_cast<char>((n >> 24) & 0xFF));
  out.push_back(static_cast<char>((n >> 16) & 0xFF));
  out.push_back(static_cast<char>((n >> 8) & 0xFF));
  out.push_back(static_cast<char>(n & 0xFF));
  out.append(payload);
}

std::string EncodeFrame(std::string_view payload) {
  std::string out;
  out.reserve(kFrameHeaderSize + payload.size());
  AppendFrame(out, payload);
  return out;
}

FrameDecoder::FrameDecoder(uint32_t max_frame_size) : max_frame_size_(max_frame_size) {}

void FrameDecoder::Feed(const char* data, std::size_t size) {
  if (failed_) return;
  // Compact consumed bytes before growing, so the buffer stays about one frame long.
  if (read_pos_ > 0 && (read_pos_ == buffer_.size() || read_pos_ > 65536)) {
    buffer_.erase(0, read_pos_);
    read_pos_ = 0;
  }
  buffer_.append(data, size);
}

uint32_t FrameDecoder::pending_length() const {
  if (failed_ || buffered() < kFrameHeaderSize) return 0;
  const auto* p = reinterpret_cast<const unsigned char*>(buffer_.data() + read_pos_);
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

FrameDecoder::Status FrameDecoder::Next(std::string& payload) {
  if (failed_) return Status::kOversized;
  const std::size_t available = buffer_.size() - read_pos_;
  if (available < kFrameHeaderSize) return Status::kNeedMore;
  const auto* p = reinterpret_cast<const unsigned char*>(buffer_.data() + read_pos_);
  const uint32_t n =
      (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
  if (n > max_frame_size_) {
    failed_ = true;
    bad_length_ = n;
    buffer_.clear();
    read_pos_ = 0;
    return Status::kOversized;
  }
  if (available < kFrameHeaderSize + n) return Status::kNeedMore;
  payload.assign(buffer_, read_pos_ + kFrameHeaderSize, n);
  read_pos_ += kFrameHeaderSize + n;
  return Status::kFrame;
}

}  // namespace skylane
