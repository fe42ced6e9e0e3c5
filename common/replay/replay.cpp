#include "common/replay/replay.h"

#include <cstdio>
#include <cstring>

#include "common/drp/drp_rules.h"

namespace skylane {

namespace {
void Mix(uint64_t* h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    *h ^= p[i];
    *h *= 0x100000001b3ULL;
  }
}
template <typename T>
void MixValue(uint64_t* h, T v) {
  Mix(h, &v, sizeof v);
}
}  // namespace

void SetHeaderWorld(const World& world, ReplayHeader* header) {
  header->world = world.config();
  if (const DrpEpisode* drp = DrpEpisodeOf(world)) header->drp = drp->config();
  if (const LifelongRules* l = LifelongOf(world)) {
    header->lifelong = true;
    header->assigner = l->config().assigner;
    header->collisions = l->config().collisions;
  }
}

ReplayDrpDrone ToReplay(const DrpDrone& d) {
  return {d.x, d.y, d.at, d.start, d.target, d.reached, d.done};
}

std::string MapHash(const Graph& graph) {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64 offset basis
  MixValue(&h, graph.step_length());
  MixValue(&h, static_cast<int64_t>(graph.NumNodes()));
  for (const Node& n : graph.nodes()) {
    MixValue(&h, n.x);
    MixValue(&h, n.y);
  }
  for (const Edge& e : graph.edges()) {
    MixValue(&h, static_cast<int32_t>(e.u));
    MixValue(&h, static_cast<int32_t>(e.v));
    MixValue(&h, e.cost);
    MixValue(&h, static_cast<int32_t>(e.steps));
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace skylane
