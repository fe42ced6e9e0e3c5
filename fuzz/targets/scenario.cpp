// Fuzz target: a scenario file (ParseScenario), checked against a 9-node map and unchecked.
#include "common/maps/scenario.h"

#include <stdexcept>

#include "fuzz/fuzz_check.h"

using skylane::fuzz::Check;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = skylane::fuzz::Text(data, size);
  for (const int num_nodes : {0, 9}) {
    try {
      const skylane::Scenario sc = skylane::ParseScenario(text, "fuzz.json", num_nodes);
      for (const skylane::Task& t : sc.episodes) {
        for (const skylane::NodeId n : t.starts) Check(n >= 0, "node ids are not negative");
        for (const skylane::NodeId n : t.goals) Check(n >= 0, "node ids are not negative");
        if (num_nodes > 0) Check(skylane::ValidateTask(t, num_nodes).empty(), "tasks are valid");
      }
      const skylane::Scenario back =
          skylane::ParseScenario(skylane::SerializeScenario(sc), "back.json", num_nodes);
      Check(back.episodes == sc.episodes && back.map == sc.map, "a scenario round-trips");
    } catch (const std::runtime_error& e) {
      Check(skylane::fuzz::StartsWith(e.what(), "fuzz.json: "), "a scenario error names the file");
    }
  }
  return 0;
}
