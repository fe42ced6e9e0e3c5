// The exception a lifelong run (MARL-SA's learner or the search baseline) throws once its
// stop_requested() has turned true (SIGTERM or SIGINT): where it stopped, for the log.
#pragma once

#include <string>

namespace skylane {

struct LifelongStopped {
  std::string where;  // e.g. "round 1/2, training episode 3/4, step 120"
};

}  // namespace skylane
