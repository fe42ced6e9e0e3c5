// Tests of scenario files: round trip, and every untrusted number refused with file and field.
#include "common/maps/scenario.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>

#include "device_inputs.h"

namespace skylane {
namespace {

std::string ErrorOf(const std::string& text, int num_nodes = 0) {
  try {
    ParseScenario(text, "sc.json", num_nodes);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Scenario, RoundTrip) {
  Scenario sc;
  sc.map = "near-grid9";
  sc.episodes = {Task{{0, 8}, {8, 0}}, Task{{1, 2, 3}, {4, 5, 6}}};
  const Scenario back = ParseScenario(SerializeScenario(sc), "x.json", 9);
  EXPECT_EQ(back.map, "near-grid9");
  EXPECT_EQ(back.episodes, sc.episodes);
}

TEST(Scenario, NodeIdsAreIntegersInRange) {
  // 6.9e67 once overflowed in the JSON conversion and 0.9 was silently truncated to 0.
  for (const char* id : {"6.9e67", "0.9", "-1", "1000000", "99999999999999999999", "\"3\"", "[]"}) {
    const std::string err = ErrorOf(std::string(R"({"map":"m","episodes":[{"starts":[1,)") + id +
                                    R"(],"goals":[2,3]}]})");
    EXPECT_TRUE(Contains(err, "sc.json: episodes[0].starts[1]: a node id must be an integer"))
        << id << ": " << err;
    EXPECT_TRUE(Contains(err, "[0, 999999]")) << err;
  }
  EXPECT_TRUE(
      Contains(ErrorOf(R"({"episodes":[{"starts":[0],"goals":[1.5]}]})"), "episodes[0].goals[0]"));
  EXPECT_TRUE(Contains(ErrorOf(R"({"episodes":[{"starts":7,"goals":[1]}]})"),
                       "episodes[0].starts: must be an array"));
  EXPECT_TRUE(Contains(ErrorOf(R"({"episodes":[{"starts":[0],"goals":[12]}]})", 9),
                       "episodes[0]: drone 0: goal 12 is not a node"));
}

TEST(Scenario, TheMapIsAStringAndNestingIsBounded) {
  EXPECT_TRUE(Contains(ErrorOf(R"({"map":7,"episodes":[]})"),
                       "sc.json: \"map\" must be a string (the map's name), got 7"));
  const std::string deep = R"({"episodes":[],"x":)" + std::string(100000, '[');
  EXPECT_TRUE(Contains(ErrorOf(deep), "sc.json: nesting 100001 levels deep"));
  EXPECT_TRUE(Contains(ErrorOf("{\"episodes\": ["), "sc.json: invalid JSON"));
}

TEST(Scenario, AFifoOrDeviceIsRefusedWithoutReading) {
  testing_support::ExpectDevicesAndFifosRefused(
      "scenario-fifo.json", "scenario file", [](const std::string& path) { LoadScenario(path); });
}

}  // namespace
}  // namespace skylane
