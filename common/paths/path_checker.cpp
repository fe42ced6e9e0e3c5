#include "common/paths/path_checker.h"

#include <algorithm>
#include <map>
#include <sstream>

namespace skylane {
namespace {

// The directed edge a drone occupies while going from state a to state b, if any.
bool FlightBetween(const Position& a, const Position& b, NodeId* from, NodeId* to) {
  if (a.OnEdge()) {
    *from = a.node;
    *to = a.next;
    return true;
  }
  if (b.OnEdge()) {
    *from = b.node;
    *to = b.next;
    return true;
  }
  if (a.node != b.node) {
    *from = a.node;
    *to = b.node;
    return true;
  }
  return false;
}

std::string Describe(const Position& p) {
  std::ostringstream s;
  if (p.OnEdge()) {
    s << "on " << p.node << "->" << p.next << " (" << p.progress << "/" << p.edge_steps << ")";
  } else {
    s << "at " << p.node;
  }
  return s.str();
}

}  // namespace

std::string CheckResult::Summary() const {
  std::ostringstream s;
  for (const auto& e : errors) s << "error: " << e << "\n";
  for (const auto& c : conflicts) {
    s << ToString(c.type) << " drones " << c.a << "/" << c.b << " t=" << c.time << " node "
      << c.node;
    if (c.node2 != kNoNode) s << "->" << c.node2;
    s << "\n";
  }
  return s.str();
}

int PathsCost(const std::vector<TimedPath>& paths) {
  int c = 0;
  for (const auto& p : paths) c += std::max(0, static_cast<int>(p.states.size()) - 1);
  return c;
}

CheckResult CheckPaths(const Graph& graph, const Task& task, const std::vector<TimedPath>& paths,
                       const CheckOptions& options) {
  CheckResult r;
  const int n = static_cast<int>(paths.size());
  if (n != task.NumDrones()) {
    r.errors.push_back("expected " + std::to_string(task.NumDrones()) + " paths, got " +
                       std::to_string(n));
    r.ok = false;
    return r;
  }
  // 1. Each path on its own.
  for (int i = 0; i < n; ++i) {
    const auto& st = paths[i].states;
    const std::string who = "drone " + std::to_string(i);
    if (st.empty()) {
      r.errors.push_back(who + ": empty path");
      continue;
    }
    if (st[0].OnEdge() || st[0].node != task.starts[i]) {
      r.errors.push_back(who + ": starts " + Describe(st[0]) + ", expected at " +
                         std::to_string(task.starts[i]));
    }
    for (size_t t = 0; t < st.size(); ++t) {
      const Position& p = st[t];
      if (!graph.ValidNode(p.node) || (p.OnEdge() && !graph.ValidNode(p.next))) {
        r.errors.push_back(who + " t=" + std::to_string(t) + ": unknown node");
        break;
      }
      if (p.OnEdge()) {
        const EdgeId e = graph.FindEdge(p.node, p.next);
        if (e == kNoEdge || p.edge_steps != graph.edge(e).steps || p.progress < 1 ||
            p.progress >= p.edge_steps) {
          r.errors.push_back(who + " t=" + std::to_string(t) + ": impossible state " + Describe(p));
          break;
        }
      }
      if (!p.OnEdge() && p.node == task.goals[i] && t + 1 < st.size()) {
        r.errors.push_back(who + " t=" + std::to_string(t) +
                           ": reaches its goal before the path ends");
      }
      if (t == 0) continue;
      const Position& q = st[t - 1];
      bool ok;
      if (q.OnEdge()) {
        ok = (q.progress + 1 < q.edge_steps)
                 ? (p == Position{q.node, q.next, q.progress + 1, q.edge_steps})
                 : (!p.OnEdge() && p.node == q.next);
      } else if (p.OnEdge()) {
        ok = p.node == q.node && p.progress == 1;
      } else {
        ok = p.node == q.node ||
             (graph.Adjacent(q.node, p.node) && graph.Steps(q.node, p.node) == 1);
      }
      if (!ok) {
        r.errors.push_back(who + " t=" + std::to_string(t) + ": cannot go from " + Describe(q) +
                           " to " + Describe(p));
        break;
      }
    }
    if (options.require_arrival && (st.back().OnEdge() || st.back().node != task.goals[i])) {
      r.errors.push_back(who + ": ends " + Describe(st.back()) + ", not at goal " +
                         std::to_string(task.goals[i]));
    }
  }
  if (!r.errors.empty()) {
    r.ok = false;
    return r;
  }
  // 2. Conflicts between paths.
  size_t horizon = 0;
  for (const auto& p : paths) horizon = std::max(horizon, p.states.size());
  auto parked = [&](int i) {
    const auto& st = paths[i].states;
    return !options.vanish_at_goal && !paths[i].crashed && !st.back().OnEdge() &&
           st.back().node == task.goals[i];
  };
  for (size_t t = 0; t < horizon; ++t) {
    std::map<NodeId, std::vector<int>> at;
    for (int i = 0; i < n; ++i) {
      const auto& st = paths[i].states;
      if (t < st.size()) {
        if (!st[t].OnEdge()) at[st[t].node].push_back(i);
      } else if (parked(i)) {
        at[st.back().node].push_back(i);
      }
    }
    for (const auto& [node, who] : at) {
      for (size_t a = 0; a < who.size(); ++a) {
        for (size_t b = a + 1; b < who.size(); ++b) {
          if (t == 0) continue;  // starts are distinct by task validity
          r.conflicts.push_back(
              Conflict{EventType::kVertexCollision, who[a], who[b], static_cast<int>(t), node});
        }
      }
    }
    if (t == 0) continue;
    for (int a = 0; a < n; ++a) {
      const auto& sa = paths[a].states;
      NodeId fa, ta;
      if (t >= sa.size() || !FlightBetween(sa[t - 1], sa[t], &fa, &ta)) continue;
      for (int b = a + 1; b < n; ++b) {
        const auto& sb = paths[b].states;
        NodeId fb, tb;
        if (t >= sb.size() || !FlightBetween(sb[t - 1], sb[t], &fb, &tb)) continue;
        if (fa == tb && ta == fb) {
          r.conflicts.push_back(
              Conflict{EventType::kEdgeCollision, a, b, static_cast<int>(t), fa, ta});
        }
      }
    }
  }
  r.ok = r.conflicts.empty();
  return r;
}

void PathRecorder::Start(const World& world) {
  paths_.assign(world.NumDrones(), TimedPath{});
  open_.assign(world.NumDrones(), 1);
  for (int i = 0; i < world.NumDrones(); ++i) paths_[i].states.push_back(world.drones()[i].pos);
}

void PathRecorder::Record(const World& world) {
  for (int i = 0; i < world.NumDrones(); ++i) {
    if (!open_[i]) continue;
    const DroneState& d = world.drones()[i];
    paths_[i].states.push_back(d.pos);
    if (!d.Active()) open_[i] = 0;
    if (d.status == DroneStatus::kCrashed) paths_[i].crashed = true;
  }
}

}  // namespace skylane
