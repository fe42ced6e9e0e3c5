// Tests of map files: the four shipped maps, the DRP importer, the generator, and every bad-file
// case.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/maps/map_file.h"
#include "common/maps/map_generator.h"
#include "common/maps/map_import.h"

namespace skylane {
namespace {

std::string ErrorOf(const std::string& text, const MapLoadOptions& o = {}) {
  try {
    ParseMap(text, "bad.json", o);
  } catch (const MapError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Map, ShippedPaperMapsLoad) {
  const std::pair<const char*, int> maps[] = {
      {"near-grid9", 9}, {"aoba18", 18}, {"near-grid20", 20}, {"aoba43", 43}};
  for (const auto& [name, nodes] : maps) {
    const Map m = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/" + name + ".json");
    EXPECT_EQ(m.graph->NumNodes(), nodes) << name;
    EXPECT_EQ(m.name, name);
    EXPECT_TRUE(m.graph->IsConnected());
    EXPECT_DOUBLE_EQ(m.graph->step_length(), 5.0);
    EXPECT_TRUE(Contains(m.metadata_json, "MIT")) << "licence note kept in " << name;
  }
}

TEST(Map, ImportDrpMatchesTheShippedFile) {
  const std::string dir = std::string(SKYLANE_TEST_DATA_DIR) + "/drp_map_3x3";  // the authors' CSVs
  const Map imported = ImportDrpMap(dir, {5.0, "near-grid9"});
  const Map shipped = LoadMap(std::string(SKYLANE_MAPS_DIR) + "/near-grid9.json");
  ASSERT_EQ(imported.graph->NumEdges(), shipped.graph->NumEdges());
  for (EdgeId e = 0; e < shipped.graph->NumEdges(); ++e) {
    EXPECT_EQ(imported.graph->edge(e).u, shipped.graph->edge(e).u);
    EXPECT_NEAR(imported.graph->edge(e).cost, shipped.graph->edge(e).cost, 1e-9);
    EXPECT_EQ(imported.graph->edge(e).steps, shipped.graph->edge(e).steps);
  }
}

TEST(Map, ImportDrpFixture) {
  const std::string dir = std::string(SKYLANE_TEST_DATA_DIR) + "/drp_tiny";
  const Map m = ImportDrpMap(dir, {5.0, "tiny"});
  ASSERT_EQ(m.graph->NumNodes(), 3);
  ASSERT_EQ(m.graph->NumEdges(), 2);
  EXPECT_DOUBLE_EQ(m.graph->edge(0).cost, 10.0);  // (0,0)-(6,8)
  EXPECT_EQ(m.graph->edge(0).steps, 2);
  EXPECT_EQ(m.graph->edge(1).steps, 1);
}

TEST(Map, RoundTrip) {
  GenerateOptions o;
  o.nodes = 30;
  o.kind = MapKind::kRoad;
  const Map m = GenerateMap(o);
  const Map back = ParseMap(SerializeMap(m), "x.json");
  ASSERT_EQ(back.graph->NumNodes(), 30);
  ASSERT_EQ(back.graph->NumEdges(), m.graph->NumEdges());
  for (EdgeId e = 0; e < m.graph->NumEdges(); ++e) {
    EXPECT_EQ(back.graph->edge(e).steps, m.graph->edge(e).steps);
  }
}

TEST(Map, StringIdsBecomeDense) {
  const Map m = ParseMap(
      R"({"nodes":[{"id":"a","x":0,"y":0},{"id":"b","x":3,"y":4}],"edges":[{"u":"b","v":"a"}]})",
      "s.json");
  EXPECT_EQ(m.file_ids[0], "a");
  EXPECT_EQ(m.graph->edge(0).u, 1);
  EXPECT_DOUBLE_EQ(m.graph->edge(0).cost, 5.0);  // no cost: Euclidean length
}

TEST(MapErrors, EachBadCaseNamesFileAndEntry) {
  const std::string two = R"("nodes":[{"id":0},{"id":1}])";
  EXPECT_TRUE(Contains(ErrorOf("{nodes: ["), "bad.json: invalid JSON"));
  EXPECT_TRUE(Contains(ErrorOf("{" + two + R"(,"edges":[{"u":0,"v":7,"cost":1}]})"),
                       "bad.json: edges[0]: unknown node 7"));
  EXPECT_TRUE(
      Contains(ErrorOf("{" + two + R"(,"edges":[{"u":0,"v":1,"cost":1},{"u":1,"v":0,"cost":2}]})"),
               "edges[1]: duplicate edge 1-0"));
  EXPECT_TRUE(Contains(ErrorOf("{" + two + R"(,"edges":[{"u":1,"v":1,"cost":1}]})"),
                       "edges[0]: self loop"));
  EXPECT_TRUE(Contains(ErrorOf("{" + two + R"(,"edges":[{"u":0,"v":1,"cost":0}]})"),
                       "edges[0]: cost must be finite and > 0, got 0"));
  EXPECT_TRUE(Contains(ErrorOf("{" + two + R"(,"edges":[{"u":0,"v":1,"cost":-3}]})"), "got -3"));
  EXPECT_TRUE(Contains(ErrorOf("{" + two + R"(,"edges":[{"u":0,"v":1,"cost":1e999}]})"),
                       "invalid JSON"));  // JSON has no infinity: the parser rejects it
  EXPECT_TRUE(Contains(ErrorOf("{" + two + R"(,"edges":[{"u":0,"v":1,"cost":"x"}]})"),
                       "\"cost\" must be a number"));
  EXPECT_TRUE(Contains(ErrorOf(R"({"nodes":[],"edges":[]})"), "empty map"));
  EXPECT_TRUE(Contains(ErrorOf(R"({"nodes":[{"id":0},{"id":0}],"edges":[]})"),
                       "nodes[1]: duplicate node id 0"));
  const std::string disc =
      R"({"nodes":[{"id":0},{"id":1},{"id":2}],"edges":[{"u":0,"v":1,"cost":1}]})";
  EXPECT_TRUE(Contains(ErrorOf(disc), "disconnected"));
  EXPECT_EQ(ErrorOf(disc, MapLoadOptions{.allow_disconnected = true}), "");
  EXPECT_TRUE(
      Contains(ErrorOf(R"({"step_length":0,"nodes":[{"id":0}],"edges":[]})"), "step_length"));
}

std::string TwoNodeMap(const std::string& cost, const std::string& step_length = "1") {
  return R"({"step_length":)" + step_length +
         R"(,"nodes":[{"id":0},{"id":1}],"edges":[{"u":0,"v":1,"cost":)" + cost + "}]}";
}

TEST(MapLimits, EdgeCostsBeyondTheStepLimitAreRefusedBeforeConversion) {
  // 1e300 and 4.67e9 once wrapped to 1-step edges, 2e9 to nonsense, 5e8 to a 2e9-step episode.
  for (const char* cost : {"1e300", "4.67e9", "2e9", "5e8", "100001"}) {
    const std::string err = ErrorOf(TwoNodeMap(cost));
    EXPECT_TRUE(Contains(err, "bad.json: edges[0]")) << cost << ": " << err;
    EXPECT_TRUE(Contains(err, "\"cost\"")) << err;
    EXPECT_TRUE(Contains(err, "limit of 100000 steps per edge")) << err;
  }
  EXPECT_EQ(ErrorOf(TwoNodeMap("100000")), "");       // exactly the limit
  EXPECT_EQ(ErrorOf(TwoNodeMap("5e8", "5000")), "");  // 1e5 steps at a longer step
  EXPECT_TRUE(Contains(ErrorOf(TwoNodeMap("1", "1e-300")), "steps per edge"));
}

TEST(MapLimits, TheStepsOfAllEdgesAreBounded) {
  // A chain of 1,001 edges of 100,000 steps each: every path length must fit an int.
  std::ostringstream text;
  text << R"({"nodes":[)";
  for (int i = 0; i <= 1001; ++i) text << (i ? "," : "") << R"({"id":)" << i << "}";
  text << R"(],"edges":[)";
  for (int i = 0; i < 1001; ++i) {
    text << (i ? "," : "") << R"({"u":)" << i << R"(,"v":)" << i + 1 << R"(,"cost":100000})";
  }
  text << "]}";
  const std::string err = ErrorOf(text.str());
  EXPECT_TRUE(Contains(err, "edges[1000]")) << err;
  EXPECT_TRUE(Contains(err, "100000000 per graph")) << err;
}

TEST(MapLimits, DeepNestingIsRefusedWithoutRecursion) {
  const std::string deep(100000, '[');
  for (const std::string& text : {R"({"nodes":[{"id":0}],"edges":[],"metadata":)" + deep + "}",
                                  R"({"nodes":[{"id":)" + deep + "}],\"edges\":[]}", deep}) {
    const std::string err = ErrorOf(text);
    EXPECT_TRUE(Contains(err, "bad.json: nesting")) << err.substr(0, 200);
    EXPECT_TRUE(Contains(err, "limit of 64")) << err.substr(0, 200);
  }
  // Brackets inside strings are not nesting.
  EXPECT_EQ(ErrorOf(R"({"nodes":[{"id":"[[[[","name":"{{{"}],"edges":[],"metadata":{"a":")" + deep +
                    R"("}})"),
            "");
}

TEST(MapLimits, IdsAreStringsOrIntegersAndTheNameIsAString) {
  EXPECT_TRUE(Contains(ErrorOf(R"({"nodes":[{"id":0.9}],"edges":[]})"),
                       "nodes[0]: \"id\" must be a non-empty string or an integer, got 0.9"));
  EXPECT_TRUE(Contains(ErrorOf(R"({"nodes":[{"id":6.9e67}],"edges":[]})"), "nodes[0]: \"id\""));
  EXPECT_TRUE(Contains(ErrorOf(R"({"nodes":[{"id":0},{"id":1}],"edges":[{"u":0,"v":0.9}]})"),
                       "edges[0]: unknown node 0.9"));
  EXPECT_TRUE(Contains(ErrorOf(R"({"name":5,"nodes":[{"id":0}],"edges":[]})"),
                       "bad.json: \"name\" must be a string, got 5"));
}

TEST(MapLimits, DrpImportChecksNodeIdsBeforeConversion) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("skylane-drp-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "node.csv") << "ID,x,y,z,station\n0,0,0,0,0\n1,3,4,0,0\n";
  for (const char* edge : {"0,6.9e67", "0,0.9", "0,-1", "0,2"}) {
    std::ofstream(dir / "edge.csv") << "from,to\n" << edge << "\n";
    try {
      ImportDrpMap(dir.string(), {5.0, "x"});
      ADD_FAILURE() << edge;
    } catch (const MapError& e) {
      EXPECT_TRUE(Contains(e.what(), "edge.csv: line 2: unknown node")) << e.what();
    }
  }
  std::ofstream(dir / "node.csv") << "ID,x,y,z,station\n0,0,0,0,0\n1,3e300,4,0,0\n";
  std::ofstream(dir / "edge.csv") << "from,to\n0,1\n";
  try {
    ImportDrpMap(dir.string(), {5.0, "x"});
    ADD_FAILURE();
  } catch (const MapError& e) {
    EXPECT_TRUE(Contains(e.what(), "steps per edge")) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(MapErrors, MissingFileNamesThePath) {
  try {
    LoadMap("/nonexistent/x.json");
    FAIL();
  } catch (const MapError& e) {
    EXPECT_TRUE(Contains(e.what(), "/nonexistent/x.json"));
  }
  EXPECT_THROW(ResolveMapPath("no-such-map"), MapError);
  EXPECT_EQ(ResolveMapPath("aoba18"), std::string(SKYLANE_MAPS_DIR) + "/aoba18.json");
}

TEST(MapGenerator, SeededConnectedAndSized) {
  for (MapKind kind : {MapKind::kNearGrid, MapKind::kRoad}) {
    for (int n : {2, 9, 43, 1000}) {
      GenerateOptions o;
      o.kind = kind;
      o.nodes = n;
      o.seed = 5;
      const Map a = GenerateMap(o);
      EXPECT_EQ(a.graph->NumNodes(), n);
      EXPECT_TRUE(a.graph->IsConnected());
      const Map b = GenerateMap(o);
      EXPECT_EQ(SerializeMap(a), SerializeMap(b));
      o.seed = 6;
      if (n > 4) {
        EXPECT_NE(SerializeMap(a), SerializeMap(GenerateMap(o)));
      }
    }
  }
  GenerateOptions bad;
  bad.spacing = 1e300;
  EXPECT_THROW(GenerateMap(bad), std::invalid_argument);
  bad = {};
  bad.nodes = 2'000'000;
  EXPECT_THROW(GenerateMap(bad), std::invalid_argument);
}

// A FIFO with no writer: a blocking open of it waits for ever (ctest's timeout ends the test).
std::string MakeFifo(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name;
  ::unlink(path.c_str());
  EXPECT_EQ(::mkfifo(path.c_str(), 0600), 0) << path;
  return path;
}

// /dev/zero streamed into memory until an address-space cap ended it; a FIFO blocked for ever.
TEST(MapErrors, DevicesAndFifosAreRefusedWithoutReading) {
  const std::string fifo = MakeFifo("map-fifo.json");
  for (const std::string& path : {std::string("/dev/zero"), fifo}) {
    try {
      LoadMap(path);
      ADD_FAILURE() << path;
    } catch (const MapError& e) {
      EXPECT_TRUE(Contains(e.what(), path + ": map file is not a regular file")) << e.what();
    }
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("skylane-drp-fifo-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir / "node.csv");
  ASSERT_EQ(::mkfifo((dir / "node.csv").c_str(), 0600), 0);
  std::ofstream(dir / "edge.csv") << "from,to\n0,1\n";
  try {
    ImportDrpMap(dir.string(), {5.0, "x"});
    ADD_FAILURE();
  } catch (const MapError& e) {
    EXPECT_TRUE(Contains(e.what(), "node.csv: DRP map file is not a regular file")) << e.what();
  }
  std::filesystem::remove_all(dir);
  ::unlink(fifo.c_str());
}

}  // namespace
}  // namespace skylane
