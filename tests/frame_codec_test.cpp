// Tests of the length-prefixed frame codec: worked bytes, every split offset, corrupted bytes.
#include "proto/frame_codec.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace skylane {
namespace {

std::vector<std::string> SamplePayloads() {
  std::string big(3000, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7 + 3);
  return {"abc", "", std::string(1, '\0'), "hello, world", big, std::string("\x00\xff\x10", 3)};
}

std::string Concatenate(const std::vector<std::string>& payloads) {
  std::string stream;
  for (const auto& p : payloads) AppendFrame(stream, p);
  return stream;
}

std::vector<std::string> DrainAll(FrameDecoder& decoder) {
  std::vector<std::string> out;
  std::string payload;
  while (decoder.Next(payload) == FrameDecoder::Status::kFrame) out.push_back(payload);
  return out;
}

TEST(FrameCodec, WorkedByteExampleFromProtocolDoc) {
  // docs/PROTOCOL.md: the 3-byte payload 0A 01 41 is framed as 00 00 00 03 0A 01 41.
  const std::string frame = EncodeFrame(std::string("\x0a\x01\x41", 3));
  EXPECT_EQ(frame, std::string("\x00\x00\x00\x03\x0a\x01\x41", 7));
  const std::string big = EncodeFrame(std::string(0x010203, 'x'));
  EXPECT_EQ(big.substr(0, 4), std::string("\x00\x01\x02\x03", 4));
}

TEST(FrameCodec, DecodesWholeStreamAtOnce) {
  const auto payloads = SamplePayloads();
  FrameDecoder decoder;
  decoder.Feed(Concatenate(payloads));
  EXPECT_EQ(DrainAll(decoder), payloads);
  EXPECT_EQ(decoder.buffered(), 0u);
}

TEST(FrameCodec, StreamSplitAtEveryByteOffsetDecodesIdentically) {
  const auto payloads = SamplePayloads();
  const std::string stream = Concatenate(payloads);
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    FrameDecoder decoder;
    decoder.Feed(stream.data(), cut);
    auto got = DrainAll(decoder);
    decoder.Feed(stream.data() + cut, stream.size() - cut);
    auto rest = DrainAll(decoder);
    got.insert(got.end(), rest.begin(), rest.end());
    ASSERT_EQ(got, payloads) << "split at offset " << cut;
    ASSERT_EQ(decoder.buffered(), 0u);
  }
}

TEST(FrameCodec, StreamFedOneByteAtATime) {
  const auto payloads = SamplePayloads();
  const std::string stream = Concatenate(payloads);
  FrameDecoder decoder;
  std::vector<std::string> got;
  for (char c : stream) {
    decoder.Feed(&c, 1);
    auto part = DrainAll(decoder);
    got.insert(got.end(), part.begin(), part.end());
  }
  EXPECT_EQ(got, payloads);
}

TEST(FrameCodec, TruncatedFrameStaysPending) {
  const std::string frame = EncodeFrame("0123456789");
  FrameDecoder decoder;
  decoder.Feed(frame.data(), frame.size() - 3);
  std::string payload;
  EXPECT_EQ(decoder.Next(payload), FrameDecoder::Status::kNeedMore);
  EXPECT_EQ(decoder.buffered(), frame.size() - 3);
  EXPECT_FALSE(decoder.failed());
}

TEST(FrameCodec, OversizedLengthFailsForGood) {
  FrameDecoder decoder(16);
  decoder.Feed(EncodeFrame(std::string(16, 'a')));  // exactly the limit is fine
  std::string payload;
  ASSERT_EQ(decoder.Next(payload), FrameDecoder::Status::kFrame);
  EXPECT_EQ(payload, std::string(16, 'a'));
  decoder.Feed(EncodeFrame(std::string(17, 'b')));
  EXPECT_EQ(decoder.Next(payload), FrameDecoder::Status::kOversized);
  EXPECT_TRUE(decoder.failed());
  EXPECT_EQ(decoder.bad_length(), 17u);
  decoder.Feed(EncodeFrame("ok"));
  EXPECT_EQ(decoder.Next(payload), FrameDecoder::Status::kOversized);
}

// Corrupting any single byte of a stream never crashes the decoder and never yields more bytes
// than were fed; a corrupted header byte either changes the frame boundaries or trips the limit,
// a corrupted payload byte changes exactly that frame's content.
TEST(FrameCodec, SingleCorruptedBytesAreContained) {
  const std::vector<std::string> payloads = {"first", "second frame", "3", "fourth"};
  const std::string stream = Concatenate(payloads);
  constexpr uint32_t kLimit = 64;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    for (unsigned char flip : {0x01, 0x80, 0xFF}) {
      std::string bad = stream;
      bad[i] = static_cast<char>(bad[i] ^ flip);
      FrameDecoder decoder(kLimit);
      decoder.Feed(bad);
      std::string payload;
      std::vector<std::string> got;
      FrameDecoder::Status status;
      std::size_t total = 0;
      while ((status = decoder.Next(payload)) == FrameDecoder::Status::kFrame) {
        ASSERT_LE(payload.size(), kLimit);
        total += kFrameHeaderSize + payload.size();
        got.push_back(payload);
      }
      ASSERT_LE(total + decoder.buffered(), bad.size());
      ASSERT_NE(got, payloads) << "corruption at byte " << i << " went unnoticed";
      // Frames before the corrupted one are intact.
      std::size_t offset = 0, intact = 0;
      while (intact < payloads.size() && offset + kFrameHeaderSize + payloads[intact].size() <= i) {
        offset += kFrameHeaderSize + payloads[intact].size();
        ++intact;
      }
      ASSERT_GE(got.size(), intact);
      for (std::size_t k = 0; k < intact; ++k) ASSERT_EQ(got[k], payloads[k]);
      if (status == FrameDecoder::Status::kOversized) {
        EXPECT_GT(decoder.bad_length(), kLimit);
      }
    }
  }
}

TEST(FrameCodec, EmptyPayloadIsJustAZeroHeader) {
  std::string out;
  AppendFrame(out, "");
  EXPECT_EQ(out, std::string(4, '\0'));
}

}  // namespace
}  // namespace skylane
