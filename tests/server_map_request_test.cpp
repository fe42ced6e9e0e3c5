// A map named over the wire is a plain name of a regular file inside the server's maps folder:
// paths, "..", devices, FIFOs, symlinks leaving the folder and oversized files are refused with
// BAD_ROOM_CONFIG, quickly, with no file system detail, while another room keeps stepping.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "client/client.h"
#include "net_test_support.h"
#include "server/map_catalog.h"
#include "server/server.h"

namespace skylane {
namespace {

namespace fs = std::filesystem;
using client::Client;
using client::ClientError;

constexpr uint64_t kCap = 64 * 1024;

// A maps folder: near-grid9 copied in, plus every hostile entry the tests name.
class MapsFolder {
 public:
  MapsFolder() {
    root_ = fs::temp_directory_path() /
            ("skylane-maps-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    fs::remove_all(root_);
    dir_ = root_ / "maps";
    fs::create_directories(dir_);
    const fs::path source = fs::path(SKYLANE_MAPS_DIR) / "near-grid9.json";
    fs::copy_file(source, dir_ / "near-grid9.json");
    fs::copy_file(source, root_ / "outside.json");
    fs::create_symlink(dir_ / "near-grid9.json", dir_ / "alias.json");  // stays inside: allowed
    fs::create_symlink(root_ / "outside.json", dir_ / "escape.json");
    fs::create_symlink("/dev/zero", dir_ / "zero.json");
    EXPECT_EQ(::mkfifo((dir_ / "fifo.json").c_str(), 0600), 0);
    std::ofstream big(dir_ / "big.json");
    big << std::string(kCap + 1, ' ');
    fs::create_directory(dir_ / "folder.json");
    // A character device inside the folder needs privileges; tested when mknod works.
    has_device_ = ::mknod((dir_ / "device.json").c_str(), S_IFCHR | 0600, makedev(1, 5)) == 0;
  }
  ~MapsFolder() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  std::string dir() const { return dir_.string(); }
  std::string root() const { return root_.string(); }
  bool has_device() const { return has_device_; }

 private:
  static inline int counter_ = 0;
  fs::path root_, dir_;
  bool has_device_ = false;
};

const std::vector<std::string> kHostileNames = {"../outside",
                                                "maps/near-grid9",
                                                "/dev/zero",
                                                "..",
                                                "/etc/passwd",
                                                ".hidden",
                                                "escape",
                                                "zero",
                                                "fifo",
                                                "big",
                                                "folder",
                                                "device",
                                                "no-such-map",
                                                "near-grid9.json",
                                                "",
                                                "a\\b",
                                                std::string(200, 'a')};

TEST(MapCatalog, PlainNames) {
  EXPECT_TRUE(server::IsPlainMapName("near-grid9"));
  EXPECT_TRUE(server::IsPlainMapName("aoba_43.v2"));
  for (const char* bad : {"", "..", "../x", "a/b", "/abs", ".x", "a..b", "a b", "a\\b", "-x"}) {
    EXPECT_FALSE(server::IsPlainMapName(bad)) << bad;
  }
  EXPECT_FALSE(server::IsPlainMapName(std::string(server::kMaxMapNameLength + 1, 'a')));
}

TEST(MapCatalog, LoadsOnlyRegularFilesInsideTheFolder) {
  MapsFolder folder;
  server::MapCatalog catalog(folder.dir(), kCap);
  EXPECT_EQ(catalog.LoadForClient("near-grid9").graph->NumNodes(), 9);
  EXPECT_EQ(catalog.LoadForClient("alias").graph->NumNodes(), 9);
  for (const auto& name : kHostileNames) {
    const auto start = std::chrono::steady_clock::now();
    try {
      catalog.LoadForClient(name);
      ADD_FAILURE() << "map '" << name << "' was loaded";
    } catch (const server::MapRequestError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find(folder.root()), std::string::npos) << what;
      EXPECT_EQ(what.find("/dev"), std::string::npos) << what;
      EXPECT_EQ(what.find("/etc"), std::string::npos) << what;
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1)) << name;
  }
  if (!folder.has_device()) std::cerr << "(no mknod privilege: in-folder device not tested)\n";
}

TEST(MapRequest, HostileNamesGetBadRoomConfigWhileAnotherRoomSteps) {
  MapsFolder folder;
  auto config = nettest::Config({nettest::Room("r", 1)});
  config.maps_dir = folder.dir();
  config.max_map_file_bytes = kCap;
  nettest::TestServer server(config);

  // A well-behaved client flies room "r" the whole time.
  std::atomic<int> flown{-1};
  std::thread good([&] { flown = nettest::GoodClientFlies(server.port(), "r", 1, 20); });

  Client c(nettest::Options("prober"));
  const auto& welcome = c.Connect("127.0.0.1", server.port());
  std::vector<std::string> listed(welcome.maps().begin(), welcome.maps().end());
  EXPECT_NE(std::find(listed.begin(), listed.end(), "near-grid9"), listed.end());
  int i = 0;
  for (const auto& name : kHostileNames) {
    wire::RoomConfig rc;
    rc.set_name("probe" + std::to_string(i++));
    rc.set_map(name.empty() ? "../near-grid9" : name);
    rc.set_num_drones(1);
    const auto start = std::chrono::steady_clock::now();
    try {
      c.Create(rc);
      ADD_FAILURE() << "room on map '" << name << "' was created";
    } catch (const ClientError& e) {
      EXPECT_EQ(e.code(), wire::BAD_ROOM_CONFIG) << name << ": " << e.what();
      const std::string what = e.what();
      EXPECT_EQ(what.find(folder.root()), std::string::npos) << what;
      EXPECT_EQ(what.find("/dev"), std::string::npos) << what;
      EXPECT_EQ(what.find("No such file"), std::string::npos) << what;
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2)) << name;
  }
  // A plain name of a regular file in the folder (here through an inside symlink) works.
  wire::RoomConfig ok;
  ok.set_name("fine");
  ok.set_map("alias");
  ok.set_num_drones(1);
  EXPECT_EQ(c.Create(ok).graph->NumNodes(), 9);
  c.Goodbye();
  good.join();
  EXPECT_EQ(flown, 20);
}

}  // namespace
}  // namespace skylane
