// Maps in the DRP layout: the reference's coordinate rule, edges, errors.
#include "common/drp/drp_map.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/maps/map_file.h"

namespace skylane {
namespace {

const std::string kData = std::string(SKYLANE_TEST_DATA_DIR) + "/drp";
const std::string kMaps = std::string(SKYLANE_SOURCE_DIR) + "/maps/drp";

TEST(DrpMap, PlanarMapsAreRoundedOnly) {
  EXPECT_TRUE(DrpMapIsPlanar("map_3x3"));
  EXPECT_TRUE(DrpMapIsPlanar("map_aoba00"));
  EXPECT_FALSE(DrpMapIsPlanar("map_shibuya"));
  const Map m = LoadDrpMapNamed(kMaps, "map_3x3");
  ASSERT_EQ(m.graph->NumNodes(), 9);
  EXPECT_EQ(m.graph->NumEdges(), 12);
  // node.csv row 0: 8.941407459868053, 5.520559095657372.
  EXPECT_EQ(m.graph->node(0).x, 8.94);
  EXPECT_EQ(m.graph->node(0).y, 5.52);
  EXPECT_EQ(m.name, "map_3x3");
}

TEST(DrpMap, OtherMapsAreScaledBy1e5ThenRounded) {
  const Map m = LoadDrpMap(kData + "/map_lonlat");
  ASSERT_EQ(m.graph->NumNodes(), 3);
  // Python: round(139.7023537 * 1e5, 2) == 13970235.37, round(35.6618108 * 1e5, 2) == 3566181.08.
  EXPECT_EQ(m.graph->node(0).x, 13970235.37);
  EXPECT_EQ(m.graph->node(0).y, 3566181.08);
  EXPECT_EQ(m.graph->node(1).x, 13970239.66);
  EXPECT_EQ(m.graph->NumEdges(), 2);  // "1,0" repeats "0,1": one undirected edge
  EXPECT_NEAR(m.graph->edge(0).cost, 75.09, 0.01);
  EXPECT_EQ(m.graph->edge(0).steps, 16);  // ceil(75.09 / 5)
}

TEST(DrpMap, BadFilesNameTheFileLineAndValue) {
  try {
    LoadDrpMap(kData + "/map_bad");
    FAIL() << "expected a MapError";
  } catch (const MapError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("map_bad/node.csv: line 3"), std::string::npos) << what;
    EXPECT_NE(what.find("'abc'"), std::string::npos) << what;
  }
  EXPECT_THROW(LoadDrpMap(kData + "/no_such_map"), MapError);
}

TEST(DrpMap, AFifoOrDeviceIsRefusedWithoutReading) {
  const std::string dir = ::testing::TempDir() + "/drp_map_fifo";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir + "/node.csv");
  ASSERT_EQ(::mkfifo((dir + "/node.csv").c_str(), 0600), 0);
  std::ofstream(dir + "/edge.csv") << "from,to\n0,1\n";
  try {
    LoadDrpMap(dir);
    FAIL() << "expected a MapError";
  } catch (const MapError& e) {
    EXPECT_NE(std::string(e.what()).find("node.csv: DRP map file is not a regular file"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove(dir + "/node.csv");
  std::filesystem::create_symlink("/dev/zero", dir + "/node.csv");
  EXPECT_THROW(LoadDrpMap(dir), MapError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace skylane
