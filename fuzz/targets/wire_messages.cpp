// Fuzz target: untrusted bytes off a connection, as either end reads them: the length-prefix
// frame decoder, Envelope parsing, and the conversions a client applies to server messages
// (RoomJoined's map -> GraphFromWire, StepResult and drone views -> core types). The input is
// fed in chunks whose sizes come from its first byte, so frames split at every place.
#include <stdexcept>

#include "fuzz/fuzz_check.h"
#include "proto/frame_codec.h"
#include "proto/wire.h"

using skylane::fuzz::Check;

namespace {

void Convert(const skylane::wire::Envelope& env) {
  using skylane::wire::Envelope;
  try {
    if (env.body_case() == Envelope::kRoomJoined && env.room_joined().has_map()) {
      const auto graph = skylane::wire::GraphFromWire(env.room_joined().map());
      for (const skylane::Edge& e : graph->edges()) {
        Check(e.steps >= 1 && e.steps <= skylane::kMaxEdgeSteps, "wire edge steps within limit");
      }
    }
  } catch (const std::invalid_argument&) {
    // an inconsistent map is refused; the client reports it
  }
  if (env.body_case() == Envelope::kStepResult) (void)skylane::wire::FromWire(env.step_result());
  if (env.body_case() == Envelope::kObservation) {
    (void)skylane::wire::FromWire(env.observation().drones());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t chunk = 1 + data[0] % 17;
  skylane::FrameDecoder decoder(1 << 16);
  std::string payload;
  for (size_t pos = 1; pos < size && !decoder.failed(); pos += chunk) {
    decoder.Feed(reinterpret_cast<const char*>(data) + pos, std::min(chunk, size - pos));
    for (;;) {
      const auto status = decoder.Next(payload);
      if (status != skylane::FrameDecoder::Status::kFrame) break;
      Check(payload.size() <= (1u << 16), "frames within the limit");
      skylane::wire::Envelope env;
      if (env.ParseFromString(payload)) Convert(env);
    }
  }
  // The whole input as one Envelope too (what a fuzzer mutating a message reaches fastest).
  skylane::wire::Envelope env;
  if (env.ParseFromArray(data + 1, static_cast<int>(size - 1))) Convert(env);
  return 0;
}
