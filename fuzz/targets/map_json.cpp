// Fuzz target: a JSON map file (ParseMap). Accepted maps keep the limits and round-trip; refused
// ones throw MapError naming the file.
#include "common/maps/map_file.h"
#include "fuzz/fuzz_check.h"

using skylane::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = skylane::fuzz::Text(data, size);
  skylane::Map map;
  try {
    map = skylane::ParseMap(text, "fuzz.json", {.allow_disconnected = true});
  } catch (const skylane::MapError& e) {
    Check(skylane::fuzz::StartsWith(e.what(), "fuzz.json: "), "a map error names the file");
    return 0;
  }
  const skylane::Graph& g = *map.graph;
  Check(g.NumNodes() >= 1 && g.NumNodes() <= skylane::kMaxNodes, "node count within limits");
  Check(g.TotalSteps() <= skylane::kMaxGraphSteps, "total steps within the limit");
  for (const skylane::Edge& e : g.edges()) {
    Check(e.steps >= 1 && e.steps <= skylane::kMaxEdgeSteps, "edge steps within the limit");
  }
  const skylane::Map back =
      skylane::ParseMap(skylane::SerializeMap(map), "back.json", {.allow_disconnected = true});
  Check(back.graph->NumNodes() == g.NumNodes() && back.graph->NumEdges() == g.NumEdges(),
        "a saved map loads back with the same size");
  for (skylane::EdgeId e = 0; e < g.NumEdges(); ++e) {
    Check(back.graph->edge(e).steps == g.edge(e).steps, "a saved map keeps its step counts");
  }
  return 0;
}
