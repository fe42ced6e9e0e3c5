#include "common/train/episode_record.h"

#include <sstream>

namespace skylane {

std::string EpisodeCsvHeader() {
  return "episode,round,drones,arrived,goal_rate,team_cost,all_arrived,collision,truncated,steps,"
         "epsilon,loss";
}

std::string EpisodeCsvRow(const EpisodeRecord& r) {
  std::ostringstream s;
  s << r.episode << ',' << r.round << ',' << r.drones << ',' << r.arrived << ','
    << (r.drones ? static_cast<double>(r.arrived) / r.drones : 0.0) << ',' << r.team_cost << ','
    << (r.arrived == r.drones ? 1 : 0) << ',' << (r.collision ? 1 : 0) << ','
    << (r.truncated ? 1 : 0) << ',' << r.steps << ',' << r.epsilon << ',' << r.loss;
  return s.str();
}

}  // namespace skylane
