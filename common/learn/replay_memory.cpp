#include "common/learn/replay_memory.h"

#include <algorithm>
#include <stdexcept>

#include "common/learn/byte_io.h"

namespace skylane {

void AppendRow(const SparseVector& v, SparseBatch* batch) {
  batch->index.insert(batch->index.end(), v.index.begin(), v.index.end());
  batch->value.insert(batch->value.end(), v.value.begin(), v.value.end());
  batch->EndRow();
}

ReplayMemory::ReplayMemory(int capacity) {
  if (capacity <= 0) {
    throw std::invalid_argument("ReplayMemory: capacity must be > 0, got " +
                                std::to_string(capacity));
  }
  capacity_ = static_cast<size_t>(capacity);
}

int ReplayMemory::Push(const Transition& t) {
  const int slot_index = static_cast<int>(next_);
  if (next_ == slots_.size()) slots_.emplace_back();  // still filling: next_ == size_
  Transition& slot = slots_[next_];
  // Assigning element-wise keeps the slot's vector capacity: no allocation once warmed up.
  slot.state.index.assign(t.state.index.begin(), t.state.index.end());
  slot.state.value.assign(t.state.value.begin(), t.state.value.end());
  slot.action = t.action;
  slot.reward = t.reward;
  slot.discount = t.discount;
  slot.next.index.assign(t.next.index.begin(), t.next.index.end());
  slot.next.value.assign(t.next.value.begin(), t.next.value.end());
  slot.next_valid.assign(t.next_valid.begin(), t.next_valid.end());
  slot.valid.assign(t.valid.begin(), t.valid.end());
  slot.expert = t.expert;
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
  return slot_index;
}

void ReplayMemory::Sample(int batch, Rng& rng, std::vector<int>* out) const {
  if (size_ == 0) throw std::logic_error("ReplayMemory::Sample: memory is empty");
  out->resize(batch);
  for (int i = 0; i < batch; ++i) (*out)[i] = static_cast<int>(rng.Uniform(size_));
}

void ReplayMemory::Clear() {
  size_ = 0;
  next_ = 0;
}

namespace {

constexpr uint32_t kReplayMagic = 0x50455253;  // "SREP"
// Version 2 adds each transition's own valid actions (demonstrations), version 3 each one's
// expert label (DAgger); versions 1 and 2 are still read.
constexpr uint32_t kReplayVersion = 3;

void PutSparse(const SparseVector& v, ByteWriter* w) {
  w->Put<uint32_t>(v.index.size());
  w->PutArray(v.index.data(), v.index.size());
  w->PutArray(v.value.data(), v.value.size());
}

// The fewest bytes one serialized transition takes (three counts, action, reward, discount).
constexpr size_t kMinTransitionBytes = 3 * sizeof(uint32_t) + sizeof(int32_t) + 2 * sizeof(float);

void GetSparse(ByteReader* r, SparseVector* v) {
  const uint32_t n = r->Get<uint32_t>();
  if (n > (1u << 24)) r->Fail("implausible sparse vector size " + std::to_string(n));
  r->NeedCount(n, sizeof(uint32_t) + sizeof(float), "sparse vector");
  v->index.resize(n);
  v->value.resize(n);
  r->GetArray(v->index.data(), n);
  r->GetArray(v->value.data(), n);
}

}  // namespace

std::string ReplayMemory::Serialize() const {
  uint32_t version = version_;
  for (size_t i = 0; i < size_ && version < 3; ++i) {
    if (!slots_[i].valid.empty()) version = std::max<uint32_t>(version, 2);
    if (slots_[i].expert >= 0) version = 3;
  }
  ByteWriter w;
  w.Put(kReplayMagic);
  w.Put(version);
  w.Put<uint64_t>(capacity_);
  w.Put<uint64_t>(size_);
  w.Put<uint64_t>(next_);
  for (size_t i = 0; i < size_; ++i) {
    const Transition& t = slots_[i];
    PutSparse(t.state, &w);
    w.Put<int32_t>(t.action);
    w.Put<float>(t.reward);
    w.Put<float>(t.discount);
    PutSparse(t.next, &w);
    w.Put<uint32_t>(t.next_valid.size());
    for (int a : t.next_valid) w.Put<int32_t>(a);
    if (version < 2) continue;
    w.Put<uint32_t>(t.valid.size());
    for (int a : t.valid) w.Put<int32_t>(a);
    if (version >= 3) w.Put<int32_t>(t.expert);
  }
  return w.str();
}

ReplayMemory ReplayMemory::Deserialize(const std::string& bytes, int expected_capacity) {
  ByteReader r(bytes, "replay memory");
  if (r.Get<uint32_t>() != kReplayMagic) r.Fail("bad magic");
  const uint32_t version = r.Get<uint32_t>();
  if (version < 1 || version > kReplayVersion)
    r.Fail("unsupported version " + std::to_string(version));
  const uint64_t capacity = r.Get<uint64_t>();
  const uint64_t size = r.Get<uint64_t>();
  const uint64_t next = r.Get<uint64_t>();
  if (capacity == 0 || capacity > (1u << 28) || size > capacity || next >= capacity ||
      (size < capacity && next != size)) {
    r.Fail("inconsistent sizes (capacity " + std::to_string(capacity) + ", size " +
           std::to_string(size) + ", next " + std::to_string(next) + ")");
  }
  if (expected_capacity > 0 && capacity != static_cast<uint64_t>(expected_capacity)) {
    r.Fail("capacity " + std::to_string(capacity) + " differs from this learner's " +
           std::to_string(expected_capacity));
  }
  r.NeedCount(size, kMinTransitionBytes, "replay memory");
  ReplayMemory m(static_cast<int>(capacity));
  m.slots_.resize(size);
  for (uint64_t i = 0; i < size; ++i) {
    Transition& t = m.slots_[i];
    GetSparse(&r, &t.state);
    t.action = r.Get<int32_t>();
    t.reward = r.Get<float>();
    t.discount = r.Get<float>();
    GetSparse(&r, &t.next);
    const uint32_t nv = r.Get<uint32_t>();
    if (nv > (1u << 20)) r.Fail("implausible action count");
    r.NeedCount(nv, sizeof(int32_t), "valid actions");
    t.next_valid.resize(nv);
    for (auto& a : t.next_valid) a = r.Get<int32_t>();
    if (version >= 2) {
      const uint32_t ns = r.Get<uint32_t>();
      if (ns > (1u << 20)) r.Fail("implausible action count");
      r.NeedCount(ns, sizeof(int32_t), "valid actions");
      t.valid.resize(ns);
      for (auto& a : t.valid) a = r.Get<int32_t>();
    }
    if (version >= 3) {
      t.expert = r.Get<int32_t>();
      if (t.expert < -1) r.Fail("bad expert action " + std::to_string(t.expert));
    }
  }
  m.size_ = size;
  m.next_ = next;
  m.version_ = version;
  if (!r.AtEnd()) r.Fail("trailing bytes");
  return m;
}

}  // namespace skylane
