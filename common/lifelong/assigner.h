// Who takes an order in lifelong mode: the pluggable assignment rule.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/core/types.h"
#include "common/lifelong/order.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

// A drone free to take an order: idle, AT `node`.
struct IdleDrone {
  DroneId drone = kNoDrone;
  NodeId node = kNoNode;
};

class Assigner {
 public:
  virtual ~Assigner() = default;
  virtual std::unique_ptr<Assigner> Clone() const = 0;
  virtual std::string name() const = 0;
  // Pairs waiting orders (ids into `orders`, oldest first) with idle drones; appends
  // (order id, drone) pairs to `out`. Each order and each drone at most once.
  virtual void Assign(const std::deque<int>& waiting, const std::vector<Order>& orders,
                      const std::vector<IdleDrone>& idle,
                      std::vector<std::pair<int, DroneId>>* out) = 0;
};

// The default: oldest order first, to the idle drone nearest its pick-up by shortest-path steps
// (ties: the lowest drone id). Unreachable drones are never chosen.
class NearestIdleAssigner final : public Assigner {
 public:
  explicit NearestIdleAssigner(std::shared_ptr<const ShortestPaths> paths);
  std::unique_ptr<Assigner> Clone() const override;
  std::string name() const override { return "nearest"; }
  void Assign(const std::deque<int>& waiting, const std::vector<Order>& orders,
              const std::vector<IdleDrone>& idle,
              std::vector<std::pair<int, DroneId>>* out) override;

 private:
  std::shared_ptr<const ShortestPaths> paths_;
  std::vector<char> taken_;  // scratch, per idle drone
};

// The assignment rules by name: "nearest". Throws std::invalid_argument naming the others.
std::unique_ptr<Assigner> MakeAssigner(const std::string& name,
                                       std::shared_ptr<const ShortestPaths> paths);

}  // namespace skylane
