// The server's wire messages built from core state: room info, episode start and end,
// observation, step result, and the RoomSpec <-> RoomConfig conversions.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "proto/room_spec.h"
#include "skylane.pb.h"

namespace skylane::wire {

RoomConfig ToWire(const RoomSpec& spec);
// A client's RoomConfig; unset fields keep RoomSpec's defaults except num_drones (0 stays 0 and
// is refused by the server, as in a config file).
RoomSpec FromWire(const RoomConfig& config);

RoomInfo RoomInfoMessage(const RoomSpec& spec, const std::vector<bool>& claimed, uint64_t episode,
                         bool running, bool closed);

Envelope EpisodeStartMessage(const RoomSpec& spec, uint64_t episode, const Task& task);
// `controlled[i]`: some client controls drone i (DroneView.uncontrolled is its negation).
Envelope ObservationMessage(const std::string& room, uint64_t episode, const World& world,
                            DroneId drone, const std::vector<bool>& controlled);
// A server-side event (EVENT_TIMEOUT, EVENT_UNCONTROLLED) of a drone at `node`.
Event ServerEvent(EventType type, DroneId drone, NodeId node);
// `applied` are the targets the world flew (AppliedAction of each request). `swarm`: the result
// for connections in a swarm mode (minor 4), without `drones` and `drp_obs`.
Envelope StepResultMessage(const std::string& room, uint64_t episode,
                           const skylane::StepResult& result,
                           const std::vector<Event>& server_events,
                           const std::vector<NodeId>& applied, const World& world,
                           bool swarm = false);
// The DRP fields (points, DRP state, drp_obs) and lifelong orders of `m`'s drones, which must
// already hold every drone's view in index order.
void AddWorldExtras(const World& world, SwarmObservation* m);
Envelope EpisodeEndMessage(const std::string& room, uint64_t episode, const World& world,
                           bool aborted, uint64_t transcript_hash);

// One Envelope serialized and framed (4-byte length first) once, shared by every recipient.
using Frame = std::shared_ptr<const std::string>;
Frame MakeFrame(const Envelope& message);

}  // namespace skylane::wire
