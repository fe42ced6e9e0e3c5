#include "common/replay/replay_check.h"

#include <sstream>

#include "common/drp/drp_rules.h"
#include "common/drp/world_factory.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/paths/shortest_paths.h"

namespace skylane {

namespace {
std::string Describe(const DroneState& d) {
  std::ostringstream s;
  s << "[" << d.pos.node << "," << d.pos.next << "," << d.pos.progress << "," << d.pos.edge_steps
    << "," << ToString(d.status) << "]";
  return s.str();
}
std::string Describe(const ReplayDrpDrone& d) {
  std::ostringstream s;
  s.precision(17);
  s << "[" << d.x << "," << d.y << "," << d.at << "," << d.start << "," << d.target << ","
    << d.reached << "," << d.done << "]";
  return s.str();
}
}  // namespace

ReplayCheck CheckReplay(const Replay& replay) {
  ReplayCheck out;
  World world = MakeWorld(replay.header.graph, replay.header.world, replay.header.drp);
  std::shared_ptr<const ShortestPaths> paths;
  if (replay.header.lifelong) paths = std::make_shared<const ShortestPaths>(replay.header.graph);
  for (const ReplayEpisode& ep : replay.episodes) {
    ++out.episodes;
    auto diff = [&](int t, const std::string& what) {
      if (out.first_diff.empty()) {
        out.first_diff =
            "episode " + std::to_string(ep.episode) + " step " + std::to_string(t) + ": " + what;
      }
    };
    bool same = true;
    try {
      if (replay.header.lifelong) {  // each episode flies its own orders
        LifelongConfig lc;
        lc.orders = ep.orders;
        lc.assigner = replay.header.assigner;
        lc.collisions = replay.header.collisions;
        world = MakeLifelongWorld(paths, replay.header.world, lc);
      }
      world.Reset(ep.task);
    } catch (const std::exception& e) {
      diff(0, std::string("task refused: ") + e.what());
      continue;
    }
    const LifelongRules* lifelong = LifelongOf(world);
    if (lifelong != nullptr && lifelong->events() != ep.start_orders) {
      diff(0, "order events at reset differ");
      same = false;
    }
    for (const ReplayStep& s : ep.steps) {
      if (world.done()) {
        diff(s.t, "recorded step after the world's episode ended");
        same = false;
        break;
      }
      const StepResult r = world.Step(s.actions);
      ++out.steps;
      for (int i = 0; i < world.NumDrones() && same; ++i) {
        const DroneState& w = world.drones()[i];
        const DroneState& f = s.drones[i];
        if (w.pos != f.pos || w.status != f.status) {
          diff(s.t, "drone " + std::to_string(i) + ": recorded " + Describe(f) + ", world " +
                        Describe(w));
          same = false;
        }
      }
      if (const DrpEpisode* drp = DrpEpisodeOf(world); drp != nullptr && same) {
        if (s.drp.size() != drp->drones().size()) {
          diff(s.t, "no DRP state recorded for a DRP world");
          same = false;
        }
        for (size_t i = 0; i < s.drp.size() && same; ++i) {
          const ReplayDrpDrone w = ToReplay(drp->drones()[i]);
          if (!(w == s.drp[i])) {
            diff(s.t, "drone " + std::to_string(i) + " DRP state: recorded " + Describe(s.drp[i]) +
                          ", world " + Describe(w));
            same = false;
          }
        }
      }
      if (same && r.events != s.events) {
        diff(s.t, "events: recorded " + std::to_string(s.events.size()) + ", world " +
                      std::to_string(r.events.size()) + " (or in another order)");
        same = false;
      }
      if (same && lifelong != nullptr && lifelong->events() != s.orders) {
        diff(s.t, "order events: recorded " + std::to_string(s.orders.size()) + ", world " +
                      std::to_string(lifelong->events().size()) + " (or other ones)");
        same = false;
      }
      if (same && r.team_reward != s.team_reward) {
        diff(s.t, "team_reward: recorded " + std::to_string(s.team_reward) + ", world " +
                      std::to_string(r.team_reward));
        same = false;
      }
      if (!same) break;
    }
    if (same && ((!world.done() && !ep.aborted) || world.terminated() != ep.terminated ||
                 world.truncated() != ep.truncated || world.team_cost() != ep.team_cost)) {
      diff(static_cast<int>(ep.steps.size()),
           "end: recorded terminated " + std::to_string(ep.terminated) + " truncated " +
               std::to_string(ep.truncated) + " cost " + std::to_string(ep.team_cost) +
               ", world done " + std::to_string(world.done()) + " terminated " +
               std::to_string(world.terminated()) + " truncated " +
               std::to_string(world.truncated()) + " cost " + std::to_string(world.team_cost()));
      same = false;
    }
    out.identical += same;
  }
  return out;
}

}  // namespace skylane
