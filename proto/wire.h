// Conversions between the core types (world, graph) and the wire messages of skylane.proto.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/core/graph.h"
#include "common/core/world.h"
#include "skylane.pb.h"

namespace skylane::wire {

constexpr uint32_t kProtocolMajor = PROTOCOL_MAJOR;
constexpr uint32_t kProtocolMinor = 5;

DroneView ToWire(const DroneState& state, DroneId id);
// The same into an existing view (cleared first), without a temporary message.
void ToWire(const DroneState& state, DroneId id, DroneView* out);
DroneState FromWire(const DroneView& view);
std::vector<DroneState> FromWire(const google::protobuf::RepeatedPtrField<DroneView>& views);

Event ToWire(const skylane::Event& event);
skylane::Event FromWire(const Event& event);  // only the world's event types
bool IsWorldEvent(EventType type);

MapInfo ToWire(const Graph& graph, const std::string& name);
// Rebuilds the graph a client plans on; throws std::invalid_argument on inconsistent maps.
std::shared_ptr<const Graph> GraphFromWire(const MapInfo& map);

// Rebuilds a world StepResult from the wire (world events only), for transcript hashing.
skylane::StepResult FromWire(const StepResult& result);

// FNV-1a 64 over an episode's steps: step number, each world event (type, drone, other, node,
// node2), collisions, terminated, truncated. Identical for a networked room and an in-process
// World given the same task and joint actions (docs/PROTOCOL.md, "Transcript hash").
class TranscriptHash {
 public:
  void Add(const skylane::StepResult& result);
  uint64_t value() const { return hash_; }

 private:
  void Mix(int64_t v);
  uint64_t hash_ = 14695981039346656037ull;
};

}  // namespace skylane::wire
