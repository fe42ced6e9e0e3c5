#include "common/lifelong/assigner.h"

#include <stdexcept>

namespace skylane {

NearestIdleAssigner::NearestIdleAssigner(std::shared_ptr<const ShortestPaths> paths)
    : paths_(std::move(paths)) {
  if (!paths_) throw std::invalid_argument("NearestIdleAssigner needs shortest paths");
}

std::unique_ptr<Assigner> NearestIdleAssigner::Clone() const {
  return std::make_unique<NearestIdleAssigner>(*this);
}

void NearestIdleAssigner::Assign(const std::deque<int>& waiting, const std::vector<Order>& orders,
                                 const std::vector<IdleDrone>& idle,
                                 std::vector<std::pair<int, DroneId>>* out) {
  taken_.assign(idle.size(), 0);
  size_t left = idle.size();
  for (int id : waiting) {
    if (left == 0) break;
    const std::span<const int> to_pickup = paths_->DistancesTo(orders[id].pickup);
    int best = -1;
    int best_d = kUnreachable;
    for (size_t k = 0; k < idle.size(); ++k) {
      if (taken_[k]) continue;
      const int d = to_pickup[idle[k].node];
      if (d < best_d || (d == best_d && best >= 0 && idle[k].drone < idle[best].drone)) {
        best = static_cast<int>(k);
        best_d = d;
      }
    }
    if (best < 0) continue;  // no idle drone can reach it
    taken_[best] = 1;
    --left;
    out->emplace_back(id, idle[best].drone);
  }
}

std::unique_ptr<Assigner> MakeAssigner(const std::string& name,
                                       std::shared_ptr<const ShortestPaths> paths) {
  if (name == "nearest") return std::make_unique<NearestIdleAssigner>(std::move(paths));
  throw std::invalid_argument("unknown assignment rule '" + name + "' (expected nearest)");
}

}  // namespace skylane
