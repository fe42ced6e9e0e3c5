#include "common/features/drp_encoder.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/drp/drp_rules.h"

namespace skylane {

DrpEncoder::DrpEncoder(std::shared_ptr<const SearchPolicy> search, ActionMask mask,
                       bool search_hint, int drone_blocks, const World* world)
    : Encoder(std::move(search), mask, search_hint, drone_blocks), world_(world) {
  if (world_ == nullptr || DrpEpisodeOf(*world_) == nullptr) {
    throw std::invalid_argument("DrpEncoder: needs a world under DRP rules (got " +
                                std::string(world_ ? ToString(world_->config().rules) : "none") +
                                ")");
  }
  if (world_->graph().NumNodes() != num_nodes()) {
    throw std::invalid_argument("DrpEncoder: the world's map has " +
                                std::to_string(world_->graph().NumNodes()) +
                                " nodes, the search module's " + std::to_string(num_nodes()));
  }
}

double DrpEncoder::Fraction(const DrpEpisode& episode, DroneId i) {
  const DrpDrone& d = episode.drones()[i];
  if (d.at != kNoNode || d.target == kNoNode || d.target == d.start) return 0.0;
  const Node& s = episode.graph().node(d.start);
  const Node& t = episode.graph().node(d.target);
  const double length = std::hypot(t.x - s.x, t.y - s.y);
  if (length <= 0.0) return 0.0;
  return std::clamp(std::hypot(d.x - s.x, d.y - s.y) / length, 0.0, 1.0);
}

void DrpEncoder::AddPosition(const Observation& obs, DroneId j, int offset,
                             std::map<int, double>* acc) const {
  if (obs.drones.data() != world_->drones().data() ||
      obs.drones.size() != world_->drones().size()) {
    throw std::logic_error("DrpEncoder: the observation of drone " + std::to_string(obs.self) +
                           " does not view the drones of the DRP world this encoder reads");
  }
  const DrpEpisode& episode = *DrpEpisodeOf(*world_);
  const DrpDrone& d = episode.drones()[j];
  if (d.at != kNoNode) {
    (*acc)[offset + d.at] += 1.0;
    return;
  }
  const double f = Fraction(episode, j);
  (*acc)[offset + d.start] += 1.0 - f;
  (*acc)[offset + d.target] += f;
}

}  // namespace skylane
