// Basic ids and constants shared by every part of the core.
#pragma once

#include <cstdint>

namespace skylane {

using NodeId = int32_t;   // dense node id, 0..|V|-1
using EdgeId = int32_t;   // dense edge id, 0..|E|-1
using DroneId = int32_t;  // index of a drone in the current episode, 0..N-1

constexpr NodeId kNoNode = -1;
constexpr EdgeId kNoEdge = -1;
constexpr DroneId kNoDrone = -1;

}  // namespace skylane
