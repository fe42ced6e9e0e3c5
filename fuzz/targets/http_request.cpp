// Fuzz target: the viewer endpoint's request path, without sockets. The input's bytes are what a
// client sends: an HTTP request (Beast's parser, with the server's 16 KiB head and body limits),
// answered by HttpServer::Get, or a WebSocket upgrade of /ws?room=NAME, which subscribes an
// in-memory viewer to the room and hands it the rest of the input as viewer messages (split at
// NUL bytes) through OnViewerMessage. No exception may escape (the server must never throw on
// client bytes), and every JSON document sent back must parse as strict UTF-8 JSON.
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "common/replay/replay_writer.h"
#include "fuzz/fuzz_check.h"
#include "server/http_server.h"
#include "server/room.h"
#include "server/server.h"
#include "server/server_config.h"

using skylane::fuzz::Check;

namespace {

namespace fs = std::filesystem;
namespace http = boost::beast::http;
namespace websocket = boost::beast::websocket;
using nlohmann::json;

constexpr const char* kRoom = "a";
constexpr uint32_t kMaxRequestBytes = 16384;  // the server's default head, body and message cap
constexpr int kMaxMessages = 8;               // viewer messages taken from one input

// Whether `text` is one JSON document in valid UTF-8 (nlohmann's parser refuses bad UTF-8).
bool IsJson(std::string_view text) { return json::accept(text); }

// A WebSocket viewer in memory: checks every message it is sent and keeps only a byte count,
// dropped past the same cap a real viewer has.
class FuzzViewer : public skylane::server::HttpViewer {
 public:
  explicit FuzzViewer(uint64_t max_queued) : max_queued_(max_queued) {}
  bool Push(std::shared_ptr<const std::string> message) override {
    Check(message != nullptr, "a viewer is never sent a null message");
    Check(IsJson(*message), "a viewer message is valid UTF-8 JSON");
    if (closed_ || finishing_) return !closed_;
    if (queued_ + message->size() > max_queued_) {
      Stop();
      return false;
    }
    queued_ += message->size();
    return true;
  }
  void Finish() override { finishing_ = true; }
  bool closed() const override { return closed_; }
  void Stop() override { closed_ = true; }

 private:
  uint64_t max_queued_;
  uint64_t queued_ = 0;
  bool finishing_ = false;
  bool closed_ = false;
};

// Built once: the server (one room on near-grid9, maps from the repository's maps/), its viewer
// endpoint (not listening) and a replay folder in a fresh temporary directory holding one replay.
struct Fixture {
  Fixture() {
    // Log lines are still formatted (that code runs), then dropped.
    auto logger =
        std::make_shared<spdlog::logger>("fuzz", std::make_shared<spdlog::sinks::null_sink_mt>());
    logger->set_level(spdlog::level::trace);
    spdlog::set_default_logger(logger);

    std::string pattern = (fs::temp_directory_path() / "skylane-fuzz-http-XXXXXX").string();
    Check(mkdtemp(pattern.data()) != nullptr, "a temporary replay folder");
    replay_dir = pattern;

    skylane::server::ServerConfig config;
    config.maps_dir = SKYLANE_MAPS_DIR;
    skylane::RoomSpec room;          // on near-grid9, the default map
    room.name = std::string(kRoom);  // moved in: GCC 12 -Wrestrict misfires on assign(const char*)
    room.num_drones = 2;
    config.rooms = {room};
    config.http.port = 0;
    config.http.replay_dir = replay_dir;
    config.http.max_request_bytes = kMaxRequestBytes;
    // {"record":N} makes a file in replay_dir: at most these few, and small.
    config.http.max_viewer_recordings = 3;
    config.http.max_viewer_recording_bytes = 1u << 20;
    server = std::make_unique<skylane::server::Server>(io, config);
    http_server = std::make_unique<skylane::server::HttpServer>(io, *server, config.http);

    const skylane::server::Room* r = server->FindRoom(kRoom);
    Check(r != nullptr, "the fuzz room exists");
    skylane::ReplayHeader h;
    h.map = r->spec().map;
    SetHeaderWorld(r->world(), &h);
    h.seed = r->spec().seed;
    h.policy = "fuzz";
    h.version = "fuzz";
    h.graph = r->map().graph;
    skylane::ReplayWriter writer((fs::path(replay_dir) / "small.jsonl").string(), h);
    writer.Close();
  }

  boost::asio::io_context io;
  std::string replay_dir;
  std::unique_ptr<skylane::server::Server> server;
  std::unique_ptr<skylane::server::HttpServer> http_server;
};

Fixture& TheFixture() {
  // Never destroyed (reachable, so no leak report); the replay folder goes at exit.
  static Fixture* fixture = [] {
    auto* f = new Fixture();
    static const std::string dir = f->replay_dir;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(dir, ec);
    });
    return f;
  }();
  return *fixture;
}

void CheckReply(const skylane::server::HttpReply& reply, const Fixture& f) {
  Check(reply.status >= 100 && reply.status <= 599, "an HTTP status");
  if (!reply.file.empty()) {
    Check(reply.body.empty(), "a streamed reply has no body");
    const fs::path file(reply.file);
    Check(file.parent_path() == fs::path(f.replay_dir), "a served file is in replay_dir");
  }
  if (reply.content_type == "application/json") Check(IsJson(reply.body), "a JSON reply parses");
}

void Viewer(Fixture& f, const std::string& target, std::string_view rest) {
  const std::string room = skylane::server::HttpQueryParam(target, "room");
  Check(IsJson(json(room).dump()), "a query parameter is valid UTF-8");
  auto viewer = std::make_shared<FuzzViewer>(f.http_server->config().viewer_max_queued_bytes);
  if (auto error = f.http_server->Subscribe(room, viewer)) {
    Check(IsJson(*error), "a subscribe error is valid UTF-8 JSON");
    return;  // the server sends it and closes: no message is read
  }
  for (int i = 0; i < kMaxMessages && !viewer->closed(); ++i) {
    const auto end = std::min(rest.find('\0'), rest.size());
    std::string_view text = rest.substr(0, end);
    if (text.size() > kMaxRequestBytes)
      text = text.substr(0, kMaxRequestBytes);  // read_message_max
    if (auto answer = f.http_server->OnViewerMessage(room, std::string(text))) {
      Check(IsJson(*answer), "an answer to a viewer is valid UTF-8 JSON");
    }
    if (end == rest.size()) break;
    rest.remove_prefix(end + 1);
  }
  // The viewer leaves: as when its room closes, the feed lets it go (the feed would otherwise keep
  // every viewer of every input).
  const skylane::server::Room* r = f.server->FindRoom(room);
  Check(r != nullptr, "a subscribed room exists");
  f.http_server->OnRoomClosed(*r, "fuzz input done");
}

void Run(const uint8_t* data, size_t size) {
  Fixture& f = TheFixture();
  http::request_parser<http::string_body> parser;
  parser.header_limit(kMaxRequestBytes);
  parser.body_limit(kMaxRequestBytes);
  parser.eager(true);
  boost::beast::error_code ec;
  const size_t used = parser.put(boost::asio::buffer(data, size), ec);
  if (ec || !parser.is_done()) return;  // refused (413 or closed), or the server waits for more
  http::request<http::string_body> request = parser.release();
  const std::string target(request.target());
  const std::string_view rest(reinterpret_cast<const char*>(data) + used, size - used);
  if (websocket::is_upgrade(request)) {
    if (skylane::server::HttpPath(target) == "/ws") Viewer(f, target, rest);
    return;
  }
  if (request.method() != http::verb::get && request.method() != http::verb::head) return;
  CheckReply(f.http_server->Get(target), f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    Run(data, size);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exception from client bytes: %s\n", e.what());
    Check(false, "the request path never throws on client bytes");
  }
  return 0;
}
