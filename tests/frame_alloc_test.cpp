// MakeFrame on the hot path: the same bytes as before (length prefix + the serialized message)
// built in one buffer, with no more than the frame's own allocations.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>
#include <string>

#include "proto/frame_codec.h"
#include "proto/messages.h"
#include "skylane.pb.h"

// GCC sees gtest's `new` paired with the free() below once inlined; the pair is malloc/free.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {

std::atomic<long> g_allocations{0};

}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace skylane::wire {
namespace {

Envelope ActionMessage() {
  Envelope env;
  auto* a = env.mutable_action();
  a->set_episode(12345);
  a->set_step(67);
  a->set_drone(2);
  a->set_target(41);
  return env;
}

Envelope StepResultMessage(int rewards) {
  Envelope env;
  auto* r = env.mutable_step_result();
  r->set_room("a-room-with-a-longer-name");
  r->set_episode(9);
  r->set_step(100);
  for (int i = 0; i < rewards; ++i) r->add_rewards(-1.0 * i);
  return env;
}

TEST(FrameAlloc, SameBytesAsPrefixPlusSerializedMessage) {
  for (const Envelope& m :
       {Envelope(), ActionMessage(), StepResultMessage(3), StepResultMessage(300)}) {
    const Frame frame = MakeFrame(m);
    EXPECT_EQ(*frame, EncodeFrame(m.SerializeAsString()));
  }
}

// A 3-drone step's result (about 70 bytes): serialized straight into the frame, so no payload
// string and no regrowth of the frame (before: 3 allocations).
TEST(FrameAlloc, StepResultFrameAllocatesOnlyTheFrame) {
  const Envelope m = StepResultMessage(3);
  MakeFrame(m);  // warm-up (lazy statics)
  const long before = g_allocations.load();
  const Frame frame = MakeFrame(m);
  const long used = g_allocations.load() - before;
  // The shared block holding the string, and the string's buffer (larger than the SSO).
  EXPECT_LE(used, 2) << "MakeFrame allocated " << used << " times";
  EXPECT_GT(frame->size(), kFrameHeaderSize);
}

}  // namespace
}  // namespace skylane::wire
