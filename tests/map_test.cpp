// Tests of map files: the four shipped maps, the DRP importer, the generator, and every bad-file
// case.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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
      if (n > 4) EXPECT_NE(SerializeMap(a), SerializeMap(GenerateMap(o)));
    }
  }
}

}  // namespace
}  // namespace skylane
