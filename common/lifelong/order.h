// A delivery order of lifelong mode, and where orders come from: a seeded stream or a file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/types.h"

namespace skylane {

struct Order {
  int id = 0;       // its index in the episode's order list
  int arrival = 0;  // the step it arrives at (it can be assigned from then on)
  NodeId pickup = kNoNode;
  NodeId dropoff = kNoNode;
  int deadline = -1;  // the step by which it should be dropped off; -1: none
  bool operator==(const Order&) const = default;
};

// A seeded order stream, reproducible from the seed alone.
struct OrderStreamConfig {
  double rate_per_1000_steps = 50.0;  // mean arrivals per 1,000 steps (Poisson per step)
  std::vector<NodeId> depots;         // pick-ups drawn from these; empty: from any node
  int deadline_steps = 0;             // > 0: each order's deadline is arrival + this
  uint64_t seed = 1;
};

// The orders arriving in steps 0 .. horizon-1 of a stream on a graph of `num_nodes` nodes:
// each step draws a Poisson number of arrivals, each a pick-up (uniform over the depots, or any
// node) and a different drop-off (uniform). Throws std::invalid_argument on a bad config.
std::vector<Order> GenerateOrders(int num_nodes, const OrderStreamConfig& config, int horizon);

// Orders from text: CSV (a header line "step,pickup,dropoff[,deadline]", then one order per
// line) or JSON lines ({"step": S, "pickup": P, "dropoff": D, "deadline": T}), sorted by step.
// Throws std::invalid_argument naming `what`, the line and the field on a bad row.
std::vector<Order> ParseOrders(const std::string& text, const std::string& what, int num_nodes);
// ParseOrders of a file (read with the safe reader: a regular file, size-capped).
std::vector<Order> ReadOrders(const std::string& path, int num_nodes);

}  // namespace skylane
