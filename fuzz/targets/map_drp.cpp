// Fuzz target: the DRP CSV importer (ParseDrpMap); the input is node.csv, a NUL byte, edge.csv.
#include "common/maps/map_file.h"
#include "common/maps/map_import.h"
#include "fuzz/fuzz_check.h"

using skylane::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = skylane::fuzz::Text(data, size);
  const size_t cut = text.find('\0');
  const std::string nodes = text.substr(0, cut);
  const std::string edges = cut == std::string::npos ? "" : text.substr(cut + 1);
  try {
    const skylane::Map map = skylane::ParseDrpMap(nodes, edges, "fuzz", {5.0, "fuzz"});
    for (const skylane::Edge& e : map.graph->edges()) {
      Check(e.steps >= 1 && e.steps <= skylane::kMaxEdgeSteps, "edge steps within the limit");
    }
    Check(map.graph->IsConnected(), "an imported map is connected");
  } catch (const skylane::MapError& e) {
    Check(skylane::fuzz::StartsWith(e.what(), "fuzz"), "an import error names the file");
  }
  return 0;
}
