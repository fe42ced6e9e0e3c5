#include "server/http_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/maps/json_input.h"
#include "common/replay/replay_lines.h"
#include "server/client_text.h"
#include "server/http_session.h"
#include "server/listen.h"
#include "server/room.h"
#include "server/room_recorder.h"
#include "server/server.h"

namespace skylane::server {

namespace asio = boost::asio;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kMaxListedReplays = 1000;
constexpr int kMaxNameSearch = 10000;  // taken names tried before a recording is refused

HttpReply Text(int status, const std::string& body) {
  return {status, "text/plain; charset=utf-8", body + "\n"};
}

// Client bytes (room and replay names, viewer messages) reach these documents: invalid UTF-8 is
// replaced by U+FFFD instead of throwing.
std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

HttpReply Json(const json& j) { return {200, "application/json", Dump(j) + "\n"}; }

// A file name that cannot leave its folder: letters, digits, '.', '-', '_', not starting with '.'.
bool IsPlainFileName(const std::string& name) {
  if (name.empty() || name.size() > 255 || name[0] == '.') return false;
  return std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '.' || c == '-' || c == '_';
  });
}

// Whether `in` starts with a replay header line: at most kMaxHeaderBytes, nested no deeper than
// kMaxJsonDepth (the linear scan map files get), a JSON object whose "format" is kReplayFormat.
// A hostile first line (megabytes of '[') is refused without being parsed.
constexpr std::size_t kMaxHeaderBytes = 4u << 20;

bool StartsWithReplayHeader(std::istream& in) {
  std::string first;
  for (char c; first.size() <= kMaxHeaderBytes && in.get(c) && c != '\n';) first.push_back(c);
  if (first.size() > kMaxHeaderBytes || JsonDepth(first) > kMaxJsonDepth) return false;
  const json header = json::parse(first, nullptr, /*allow_exceptions=*/false);
  return header.is_object() && header.contains("format") && header["format"].is_string() &&
         header["format"].get<std::string>() == kReplayFormat;
}

}  // namespace

std::string HttpPath(const std::string& target) { return target.substr(0, target.find('?')); }

std::string HttpQueryParam(const std::string& target, const std::string& key) {
  const auto q = target.find('?');
  if (q == std::string::npos) return "";
  std::istringstream query(target.substr(q + 1));
  std::string part;
  while (std::getline(query, part, '&')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos || part.substr(0, eq) != key) continue;
    const std::string v = part.substr(eq + 1);
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] == '%' && i + 2 < v.size() && std::isxdigit(static_cast<unsigned char>(v[i + 1])) &&
          std::isxdigit(static_cast<unsigned char>(v[i + 2]))) {
        out.push_back(static_cast<char>(std::stoi(v.substr(i + 1, 2), nullptr, 16)));
        i += 2;
      } else {
        out.push_back(v[i] == '+' ? ' ' : v[i]);
      }
    }
    return ValidUtf8(out);
  }
  return "";
}

HttpServer::HttpServer(asio::io_context& io, Server& server, HttpConfig config)
    : io_(io),
      server_(server),
      config_(std::move(config)),
      acceptor_(server.lobby()),
      recording_bytes_left_(
          std::make_shared<std::atomic<uint64_t>>(config_.max_viewer_recording_bytes)) {}

HttpServer::~HttpServer() {
  *alive_ = false;
  server_.RemoveRoomObserver(this);
  for (auto& [name, recorder] : recordings_) server_.RemoveRoomObserver(recorder.get());
}

uint16_t HttpServer::Listen() {
  if (config_.probes_only) {
    port_ = ListenOn(acceptor_, config_.host, static_cast<uint16_t>(config_.port),
                     "metrics: ", "other machines can scrape");
    spdlog::info("metrics: /healthz, /readyz and /metrics at http://{}:{}/", config_.host, port_);
    Accept();
    return port_;
  }
  port_ = ListenOn(acceptor_, config_.host, static_cast<uint16_t>(config_.port),
                   "http: ", "other machines can watch");
  server_.AddRoomObserver(this);
  spdlog::info("http: viewer at http://{}:{}/ (max {} connections, viewer queue {} bytes)",
               config_.host, port_, config_.max_connections, config_.viewer_max_queued_bytes);
  Accept();
  return port_;
}

void HttpServer::Accept() {
  acceptor_.async_accept([this](const boost::system::error_code& ec, asio::ip::tcp::socket s) {
    if (ec == asio::error::operation_aborted || shutting_down_) return;
    if (!ec) StartHttpSession(std::move(s), *this, alive_);
    Accept();
  });
}

void HttpServer::Shutdown() {
  if (shutting_down_) return;
  shutting_down_ = true;
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  server_.RemoveRoomObserver(this);
  for (auto& [name, recorder] : recordings_) server_.RemoveRoomObserver(recorder.get());
  const auto connections = connections_;
  for (const auto& weak : connections) {
    if (auto c = weak.lock()) c->Stop();
  }
  connections_.clear();
  feeds_.clear();
}

void HttpServer::Register(const std::shared_ptr<HttpConnection>& connection) {
  connections_.erase(std::remove_if(connections_.begin(), connections_.end(),
                                    [](const auto& w) { return w.expired(); }),
                     connections_.end());
  connections_.push_back(connection);
}

std::size_t HttpServer::num_connections() const {
  return static_cast<std::size_t>(std::count_if(connections_.begin(), connections_.end(),
                                                [](const auto& w) { return !w.expired(); }));
}

std::size_t HttpServer::num_viewers(const std::string& room) const {
  const auto it = feeds_.find(room);
  if (it == feeds_.end()) return 0;
  return static_cast<std::size_t>(
      std::count_if(it->second.viewers.begin(), it->second.viewers.end(), [](const Viewer& v) {
        const auto p = v.viewer.lock();
        return p && !p->closed();
      }));
}

HttpReply HttpServer::Get(const std::string& target) const {
  const std::string path = HttpPath(target);
  // The probes and the metrics: answered on the event loop (so /healthz proves it turns), from
  // counters, in a body bounded by the number of rooms.
  if (path == "/healthz") return Text(200, "ok");
  if (path == "/readyz")
    return {server_.ready() ? 200 : 503, "text/plain; charset=utf-8", server_.ReadinessText()};
  if (path == "/metrics") {
    return {200, "text/plain; version=0.0.4; charset=utf-8", server_.MetricsText()};
  }
  if (config_.probes_only)
    return Text(404, "not found (this port serves /healthz, /readyz, /metrics)");
  if (path == "/" || path == "/index.html")
    return StaticFile("index.html", "text/html; charset=utf-8");
  if (path == "/viewer.js") return StaticFile("viewer.js", "text/javascript; charset=utf-8");
  if (path == "/rooms") return Rooms();
  if (path == "/replays") return Replays();
  if (path == "/replay") return ReplayFile(HttpQueryParam(target, "path"));
  return Text(404, "not found");
}

HttpReply HttpServer::StaticFile(const std::string& file, const std::string& type) const {
  std::ifstream in(fs::path(config_.viewer_dir) / file, std::ios::binary);
  if (!in) {
    spdlog::error("http: cannot read {}/{}", config_.viewer_dir, file);
    return Text(500, "the viewer page is not installed on this server");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return {200, type, ss.str()};
}

HttpReply HttpServer::Rooms() const {
  json rooms = json::array();
  for (const Room* r : server_.Rooms()) {
    rooms.push_back({{"name", r->name()},
                     {"map", r->spec().map},
                     {"rules", ToString(r->spec().rules)},
                     {"drones", r->spec().num_drones},
                     {"episode", r->episode_published()},
                     {"step", r->step_published()},
                     {"running", r->running()},
                     {"closed", r->closed()},
                     {"viewers", num_viewers(r->name())}});
  }
  return Json({{"rooms", rooms}, {"replays", !config_.replay_dir.empty()}});
}

HttpReply HttpServer::Replays() const {
  json names = json::array();
  if (!config_.replay_dir.empty()) {
    std::vector<std::string> found;
    std::error_code ec;
    for (fs::directory_iterator it(config_.replay_dir, ec), end; !ec && it != end;
         it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (IsPlainFileName(name) && it->is_regular_file(ec) && !it->is_symlink(ec)) {
        found.push_back(name);
      }
    }
    std::sort(found.begin(), found.end());
    if (found.size() > kMaxListedReplays) found.resize(kMaxListedReplays);
    for (auto& n : found) names.push_back(n);
  }
  return Json({{"replays", names}});
}

HttpReply HttpServer::ReplayFile(const std::string& name) const {
  if (config_.replay_dir.empty()) return Text(404, "this server serves no replay files");
  if (!IsPlainFileName(name)) {
    return Text(
        400,
        "a replay is named by a plain file name (letters, digits, '.', '-', '_'): see /replays");
  }
  const fs::path path = fs::path(config_.replay_dir) / name;
  std::error_code ec;
  const auto status = fs::symlink_status(path, ec);
  if (ec || !fs::is_regular_file(status)) return Text(404, "no replay named '" + name + "'");
  const auto size = fs::file_size(path, ec);
  if (ec) return Text(404, "no replay named '" + name + "'");
  if (size > config_.max_replay_bytes) {
    return Text(413, "replay '" + name + "' is larger than " +
                         std::to_string(config_.max_replay_bytes) + " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Text(404, "no replay named '" + name + "'");
  if (!StartsWithReplayHeader(in)) {
    return Text(415, "'" + name + "' is not a " + std::string(kReplayFormat) + " file");
  }
  // Streamed by the session in chunks, never read whole here (a 60 MiB file must not stall the
  // rooms' steps, nor be copied once per fetcher).
  HttpReply reply{200, "application/x-ndjson", ""};
  reply.file = path.string();
  return reply;
}

std::shared_ptr<void> HttpServer::AcquireReplayStream() {
  if (*replay_streams_ >= config_.max_replay_streams) return nullptr;
  ++*replay_streams_;
  // Not null (a null shared_ptr would read as "no slot"), and it frees the slot when dropped.
  return std::shared_ptr<void>(replay_streams_.get(),
                               [count = replay_streams_](void*) { --*count; });
}

std::optional<std::string> HttpServer::OnViewerMessage(const std::string& room_name,
                                                       const std::string& text) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("record")) return std::nullopt;  // anything else is ignored
  const auto answer = [](const std::string& key, const std::string& value) {
    return Dump(json{{key, value}});
  };
  const json& n = j["record"];
  if (!n.is_number_integer() || n.get<int64_t>() < 1 || n.get<int64_t>() > kMaxRequestedEpisodes) {
    return answer("record_error",
                  "record: a number of episodes in 1.." + std::to_string(kMaxRequestedEpisodes));
  }
  if (config_.replay_dir.empty()) {
    return answer("record_error", "this server has no replay folder (--replay-dir)");
  }
  Room* room = server_.FindRoom(room_name);
  if (room == nullptr || room->closed()) return answer("record_error", "the room is closed");
  const auto it = recordings_.find(room_name);
  if (it != recordings_.end()) {
    if (!static_cast<RoomRecorder&>(*it->second).done()) {
      return answer("record_error", "this room is being recorded already");
    }
    room->RemoveObserver(it->second.get());
    recordings_.erase(it);
  }
  if (viewer_recordings_ >= config_.max_viewer_recordings) {
    return answer("record_error", "this server takes at most " +
                                      std::to_string(config_.max_viewer_recordings) +
                                      " recordings from viewers per run; the limit is reached");
  }
  if (*recording_bytes_left_ == 0) {
    return answer("record_error", "the byte budget for viewers' recordings (" +
                                      std::to_string(config_.max_viewer_recording_bytes) +
                                      " bytes per run) is spent");
  }
  // A file name of plain characters only, new: room-NAME-N.jsonl. The search resumes where the
  // last one for this room stopped, and gives up after a bounded number of taken names.
  std::string safe;
  for (unsigned char c : room_name) safe.push_back(std::isalnum(c) || c == '-' ? c : '_');
  int& next = next_recording_index_[room_name];
  next = std::max(next, 1);
  std::string name;
  for (int tries = 0;; ++tries, ++next) {
    if (tries == kMaxNameSearch) {
      return answer("record_error", "no free replay file name for this room");
    }
    name = "room-" + safe.substr(0, 64) + "-" + std::to_string(next) + ".jsonl";
    std::error_code ec;
    if (!fs::exists(fs::path(config_.replay_dir) / name, ec) && !ec) break;
  }
  ++next;
  try {
    auto recorder =
        std::make_unique<RoomRecorder>(*room, (fs::path(config_.replay_dir) / name).string(),
                                       static_cast<int>(n.get<int64_t>()), recording_bytes_left_);
    ++viewer_recordings_;
    room->AddObserver(recorder.get());
    recordings_[room_name] = std::move(recorder);
  } catch (const std::exception& e) {
    spdlog::error("http: cannot record room {}: {}", room_name, e.what());
    return answer("record_error", "the server could not open a replay file");
  }
  spdlog::info("http: a viewer asked to record {} episode(s) of room {} into {} ({} of {})",
               n.get<int64_t>(), room_name, name, viewer_recordings_,
               config_.max_viewer_recordings);
  return answer("recording", name);
}

HttpServer::Feed& HttpServer::FeedOf(const Room& room) {
  Feed& feed = feeds_[room.name()];
  if (!feed.header) {
    ReplayHeader h;
    h.map = room.spec().map;
    SetHeaderWorld(room.configured_world(), &h);
    h.seed = room.spec().seed;
    h.policy = "live";
    h.version = SKYLANE_VERSION;
    h.graph = room.map().graph;
    const std::string extra = "\"room\":" + Dump(json(room.name())) + ",\"live\":true";
    feed.header = std::make_shared<const std::string>(ReplayHeaderLine(h, extra));
  }
  return feed;
}

std::optional<std::string> HttpServer::Subscribe(const std::string& room_name,
                                                 const std::shared_ptr<HttpViewer>& viewer) {
  Room* room = shutting_down_ || config_.probes_only ? nullptr : server_.FindRoom(room_name);
  if (room == nullptr || room->closed()) {
    return Dump(json{{"error", "no open room named '" + Printable(room_name) + "': see /rooms"}});
  }
  Feed& feed = FeedOf(*room);
  if (!viewer->Push(feed.header)) return std::nullopt;
  Viewer v{viewer, false};
  if (feed.running) {
    if (feed.episode_complete) {
      for (const auto& line : feed.episode) {
        if (!viewer->Push(line)) return std::nullopt;
      }
    } else {
      v.waiting = true;
    }
  }
  feed.viewers.push_back(std::move(v));
  return std::nullopt;
}

void HttpServer::Publish(Feed& feed, const std::string& line, bool keep) {
  auto message = std::make_shared<const std::string>(line);
  if (keep && feed.episode_complete) {
    feed.episode_bytes += message->size();
    if (feed.episode_bytes > config_.max_history_bytes) {
      feed.episode.clear();  // too long to keep: later viewers start with the next episode
      feed.episode_complete = false;
    } else {
      feed.episode.push_back(message);
    }
  }
  auto& viewers = feed.viewers;
  for (auto& v : viewers) {
    const auto p = v.viewer.lock();
    if (p && !v.waiting && !p->closed()) p->Push(message);
  }
  viewers.erase(std::remove_if(viewers.begin(), viewers.end(),
                               [](const Viewer& v) {
                                 const auto p = v.viewer.lock();
                                 return !p || p->closed();
                               }),
                viewers.end());
}

template <class F>
void HttpServer::OnLobby(const Room& room, F f) {
  std::weak_ptr<bool> alive = alive_;
  asio::post(server_.lobby(),
             [this, alive, room = room.shared_from_this(), f = std::move(f)]() mutable {
               if (alive.expired() || shutting_down_) return;
               f(*room);
             });
}

// The room observer calls run on the room's strand: each makes its line from the room's world
// there and hands it to the lobby, which keeps the feeds.
void HttpServer::OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) {
  // The world's own episode line: a lifelong room's carries its orders (the world is reset).
  (void)task;
  OnLobby(room, [this, line = ReplayEpisodeLine(static_cast<int64_t>(episode), room.world())](
                    const Room& r) {
    Feed& feed = FeedOf(r);
    feed.episode.clear();
    feed.episode_bytes = 0;
    feed.episode_complete = true;
    feed.running = true;
    for (auto& v : feed.viewers) v.waiting = false;
    Publish(feed, line, true);
  });
}

void HttpServer::OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                            const StepResult& result) {
  OnLobby(room, [this, line = ReplayStepLine(room.world(), applied, result)](const Room& r) {
    Feed& feed = FeedOf(r);
    if (feed.viewers.empty() && !feed.episode_complete) return;
    Publish(feed, line, true);
  });
}

void HttpServer::OnRoomEpisodeEnd(const Room& room, uint64_t /*episode*/, bool aborted) {
  OnLobby(room, [this, line = ReplayEndLine(room.world(), aborted)](const Room& r) {
    Feed& feed = FeedOf(r);
    Publish(feed, line, false);
    feed.episode.clear();
    feed.episode_bytes = 0;
    feed.episode_complete = false;
    feed.running = false;
  });
}

void HttpServer::OnRoomClosed(const Room& room, const std::string& reason) {
  OnLobby(room, [this, reason](const Room& r) {
    const auto it = feeds_.find(r.name());
    if (it == feeds_.end()) return;
    Publish(it->second, Dump(json{{"closed", true}, {"reason", reason}}), false);
    for (auto& v : it->second.viewers) {
      if (auto p = v.viewer.lock()) p->Finish();
    }
    feeds_.erase(it);
  });
}

}  // namespace skylane::server
