#include "server/server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <optional>

#include "common/core/graph.h"
#include "common/maps/map_file.h"
#include "server/http_server.h"
#include "server/listen.h"
#include "server/room_recorder.h"

namespace skylane::server {

namespace asio = boost::asio;

namespace {
// How long Shutdown keeps the I/O threads for sessions still closing (each closes its socket
// within 2 s of its Close).
constexpr std::chrono::milliseconds kShutdownGrace{10000};
}  // namespace

Server::Server(asio::io_context& io, ServerConfig config,
               std::vector<asio::io_context*> room_contexts)
    : io_(io),
      lobby_(asio::make_strand(io)),
      room_contexts_(room_contexts.empty() ? std::vector<asio::io_context*>{&io}
                                           : std::move(room_contexts)),
      config_(std::move(config)),
      dispatcher_(*this),
      acceptor_(lobby_),
      accept_backoff_(lobby_),
      sweep_timer_(lobby_),
      shutdown_grace_(lobby_),
      drain_(lobby_, *this),
      rooms_factory_(config_) {
  for (asio::io_context* c : room_contexts_) {
    if (c != &io_) keep_.push_back(asio::make_work_guard(*c));
  }
  AddRoomObserver(&metrics_);
  AddRoomObserver(&drain_);
  if (config_.rooms.empty()) config_.rooms.push_back(DefaultRoom());
  for (const auto& spec : config_.rooms) {
    wire::ErrorCode code;
    std::string error;
    Room* room = CreateRoom(spec, code, error);
    if (room == nullptr) throw std::runtime_error("room '" + spec.name + "': " + error);
    const auto record = config_.record.find(spec.name);
    if (record != config_.record.end()) {
      try {
        recorders_.push_back(std::make_unique<RoomRecorder>(*room, record->second));
      } catch (const std::exception& e) {
        throw std::runtime_error("room '" + spec.name + "': record: " + e.what());
      }
      room->AddObserver(recorders_.back().get());
      spdlog::info("room {}: recording into {}", spec.name, record->second);
    }
  }
}

Server::~Server() {
  keep_.clear();
  http_.reset();  // it watches the rooms
  metrics_http_.reset();
  *alive_ = false;
  loader_.join();
}

uint16_t Server::Listen() {
  port_ = ListenOn(acceptor_, config_.host, config_.port, "", "other machines can connect");
  spdlog::info("listening on {}:{} ({} room(s), max {} connections, frame limit {} bytes)",
               config_.host, port_, rooms_.size(), config_.max_connections, config_.max_frame_size);
  Accept();
  StartSweep();
  if (config_.http.port >= 0) {
    http_ = std::make_unique<HttpServer>(io_, *this, config_.http);
    http_->Listen();
  }
  if (config_.metrics.port >= 0) {
    HttpConfig probes = config_.http;
    probes.port = config_.metrics.port;
    probes.host = config_.metrics.host;
    probes.replay_dir.clear();
    probes.probes_only = true;
    metrics_http_ = std::make_unique<HttpServer>(io_, *this, probes);
    metrics_http_->Listen();
  }
  listening_ = true;
  return port_;
}

uint16_t Server::http_port() const { return http_ ? http_->port() : 0; }

uint16_t Server::metrics_port() const { return metrics_http_ ? metrics_http_->port() : 0; }

std::string Server::ReadinessText() const {
  std::string text = ready() ? "ready\n" : "not ready\n";
  text += "maps: loaded (" + std::to_string(rooms_.size()) + " room(s))\n";
  text += std::string("accepting: ") + (listening_ && !shutting_down_ ? "yes" : "no") + "\n";
  text += std::string("draining: ") + (draining() ? "yes" : "no") + "\n";
  return text;
}

void Server::AddRoomObserver(RoomObserver* observer) {
  room_observers_.push_back(observer);
  for (auto& r : rooms_) r->AddObserver(observer);
}

void Server::RemoveRoomObserver(RoomObserver* observer) {
  room_observers_.erase(std::remove(room_observers_.begin(), room_observers_.end(), observer),
                        room_observers_.end());
  for (auto& r : rooms_) r->RemoveObserver(observer);
}

std::vector<const Room*> Server::Rooms() const {
  std::lock_guard<std::mutex> lock(rooms_mutex_);
  std::vector<const Room*> out;
  for (const auto& r : rooms_) out.push_back(r.get());
  return out;
}

std::chrono::milliseconds Server::SweepPeriod() const {
  uint32_t shortest = 1000;
  for (uint32_t v :
       {config_.idle_timeout_ms, config_.frame_timeout_ms, config_.room_idle_close_ms}) {
    if (v > 0) shortest = std::min(shortest, v);
  }
  return std::chrono::milliseconds(std::clamp<uint32_t>(shortest / 4, 10, 1000));
}

void Server::StartSweep() {
  sweep_timer_.expires_after(SweepPeriod());
  sweep_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || shutting_down_) return;
    Sweep();
    StartSweep();
  });
}

void Server::OnOwnerOf(const std::shared_ptr<Session>& session, std::function<void()> f) {
  if (session->owner() == lobby_) {  // only the lobby could change that, and we are it
    f();
  } else {
    session->PostToOwner(std::move(f));
  }
}

void Server::Sweep() {
  const auto now = std::chrono::steady_clock::now();
  const auto sessions = sessions_;  // a check may close a session
  const uint32_t idle_ms = config_.idle_timeout_ms;
  for (auto& [id, s] : sessions) {
    if (s->closing()) continue;
    // On the session's owner: its frame deadline, and its room's state.
    OnOwnerOf(s, [s, now, idle_ms] {
      if (s->closing()) return;
      if (s->CheckFrameDeadline(now)) return;
      // Idle: nothing received for the idle timeout, in no room or in a room with no episode
      // running (a running room's silent drones are handled by the step timeout and eviction;
      // its observers receive every step). A member's clock also restarts with its room's
      // activity, so the moment between two episodes never makes a listener idle. No session
      // is exempt: one waiting for a CreateRoom answer is idle once the wait passes the timeout.
      const Room* room = s->room();
      const auto last =
          room == nullptr ? s->last_input() : std::max(s->last_input(), room->last_activity());
      if (idle_ms > 0 && s->handshaken() && (room == nullptr || !room->running()) &&
          now - last > std::chrono::milliseconds(idle_ms)) {
        s->SendError(
            wire::IDLE_TIMEOUT,
            "nothing received for " + std::to_string(idle_ms) + " ms outside a running room",
            /*fatal=*/true);
      }
    });
  }
  // A client's room closes once empty: at once when its creator is gone, otherwise after
  // room_idle_close_ms; a closed client room with no member is removed.
  // (The members counted here are the room's published count; RemoveIfEmpty checks again on
  // the room's strand, where a join handed over meanwhile has arrived first.)
  for (const auto& room : rooms_) {
    if (room->creator() == kNobody || room->num_members() > 0) {
      empty_since_.erase(room.get());
      continue;
    }
    const auto since = empty_since_.emplace(room.get(), now).first->second;
    const bool creator_gone = sessions_.find(room->creator()) == sessions_.end() ||
                              sessions_.at(room->creator())->closing();
    if (room->closed() || creator_gone ||
        now - since >= std::chrono::milliseconds(config_.room_idle_close_ms)) {
      RemoveIfEmpty(room, creator_gone ? "its creator left" : "empty for too long");
    }
  }
}

void Server::RemoveIfEmpty(const std::shared_ptr<Room>& room, const std::string& reason) {
  if (!removing_.emplace(room.get(), true).second) return;  // asked already
  std::weak_ptr<bool> alive = alive_;
  room->Run([this, alive, reason](Room& r) {
    const bool empty = r.num_members() == 0;
    if (empty) r.Close(reason);
    asio::post(lobby_, [this, alive, room = r.shared_from_this(), empty] {
      if (alive.expired()) return;
      removing_.erase(room.get());
      if (!empty) return;  // someone joined meanwhile
      spdlog::info("room {} removed", room->name());
      empty_since_.erase(room.get());
      metrics_.Forget(*room);
      {
        std::lock_guard<std::mutex> lock(rooms_mutex_);
        rooms_.erase(std::remove(rooms_.begin(), rooms_.end(), room), rooms_.end());
      }
      if (draining()) ShutdownIfDrained("drain");
    });
  });
}

void Server::Accept() {
  // The connection's socket runs on the io_context itself (not the lobby strand): its handlers
  // hop to the strand that owns the session at the time (Session::Complete).
  acceptor_.async_accept(io_.get_executor(), [this](const boost::system::error_code& ec,
                                                    auto peer) {
    asio::ip::tcp::socket socket(std::move(peer));
    if (ec) {
      if (ec == asio::error::operation_aborted || shutting_down_) return;
      // E.g. out of file descriptors: back off instead of spinning.
      spdlog::warn("accept failed: {}; retrying in 100 ms", ec.message());
      accept_backoff_.expires_after(std::chrono::milliseconds(100));
      accept_backoff_.async_wait([this](const boost::system::error_code& wait_ec) {
        if (!wait_ec && !shutting_down_) Accept();
      });
      return;
    }
    if (shutting_down_) return;
    const uint64_t id = next_session_id_++;
    ++metrics_.wire().connections_accepted;
    Session::Limits limits;
    limits.max_frame_size = config_.max_frame_size;
    limits.handshake_timeout_ms = config_.handshake_timeout_ms;
    limits.max_queued_bytes = config_.max_queued_bytes;
    limits.drone_max_queued_bytes = config_.drone_max_queued_bytes;
    limits.frame_timeout_ms = config_.frame_timeout_ms;
    limits.min_frame_bytes_per_s = config_.min_frame_bytes_per_s;
    limits.buffered_total = &buffered_total_;
    limits.max_buffered_bytes = config_.max_buffered_bytes;
    limits.counters = &metrics_.wire();
    auto session = std::make_shared<Session>(std::move(socket), dispatcher_, id, limits, lobby_);
    sessions_[id] = session;
    if (sessions_.size() > config_.max_connections) {
      spdlog::warn("connection {} from {} refused: {} connections is the limit", id,
                   session->peer(), config_.max_connections);
      session->SendError(
          wire::TOO_MANY_CONNECTIONS,
          "the server accepts at most " + std::to_string(config_.max_connections) + " connections",
          /*fatal=*/true);
    } else {
      spdlog::info("connection {} from {} ({} open)", id, session->peer(), sessions_.size());
      session->Start();
    }
    Accept();
  });
}

void Server::OnSessionClosed(Session& session) {
  const uint64_t id = session.id();
  if (lobby_.running_in_this_thread()) {
    sessions_.erase(id);
    ReleaseLoopsIfDone();
    return;
  }
  std::weak_ptr<bool> alive = alive_;
  asio::post(lobby_, [this, alive, id] {
    if (alive.expired()) return;
    sessions_.erase(id);
    ReleaseLoopsIfDone();
  });
}

std::shared_ptr<Session> Server::FindSession(const Session& session) const {
  const auto it = sessions_.find(session.id());
  return it == sessions_.end() ? nullptr : it->second;
}

Room* Server::FindRoom(const std::string& name) {
  for (auto& r : rooms_) {
    if (r->name() == name) return r.get();
  }
  return nullptr;
}

int Server::RoomsOwnedBy(ParticipantId client) const {
  int n = 0;
  for (const auto& r : rooms_) n += r->creator() == client && !r->closed();
  return n;
}

bool Server::CheckNewRoom(const RoomSpec& spec, ParticipantId creator, wire::ErrorCode& code,
                          std::string& error) const {
  if (draining() || shutting_down_) {
    code = wire::NOT_ALLOWED;
    error = "the server is draining (shutting down): it takes no new rooms; use another server";
    return false;
  }
  if (spec.name.empty()) {
    code = wire::BAD_ROOM_CONFIG;
    error = "a room needs a name";
    return false;
  }
  for (const auto& r : rooms_) {
    if (r->name() == spec.name) {
      code = wire::ROOM_EXISTS;
      error = "a room named '" + spec.name + "' exists";
      return false;
    }
  }
  if (rooms_.size() >= config_.max_rooms) {
    code = wire::TOO_MANY_ROOMS;
    error = "the server hosts at most " + std::to_string(config_.max_rooms) + " rooms";
    return false;
  }
  if (creator != kNobody &&
      RoomsOwnedBy(creator) >= static_cast<int>(config_.max_rooms_per_client)) {
    code = wire::TOO_MANY_ROOMS;
    error = "a client may own at most " + std::to_string(config_.max_rooms_per_client) +
            " open room(s); leave one of yours (it closes once empty)";
    return false;
  }
  return true;
}

Room* Server::CreateRoom(RoomSpec spec, wire::ErrorCode& code, std::string& error) {
  if (!CheckNewRoom(spec, kNobody, code, error)) return nullptr;
  const RoomFactory::LoadedMap* map = rooms_factory_.Cached(spec);
  if (map == nullptr) {
    try {
      map = &rooms_factory_.Insert(spec, rooms_factory_.Load(spec, /*from_client=*/false));
    } catch (const std::exception& e) {
      metrics_.CountMapLoadFailure();
      code = wire::BAD_ROOM_CONFIG;
      error = "unknown or unreadable map '" + spec.map + "': " + e.what();
      return nullptr;
    }
  }
  return AddRoom(std::move(spec), *map, kNobody, code, error);
}

void Server::RequestRoom(RoomSpec spec, std::weak_ptr<Session> creator, RoomDone done) {
  wire::ErrorCode code = wire::ERROR_NONE;
  std::string error;
  const auto first = creator.lock();
  if (!first) return;
  const ParticipantId owner = first->id();
  if (!CheckNewRoom(spec, owner, code, error)) {
    done(nullptr, code, error);
    return;
  }
  if (!IsPlainMapName(spec.map)) {
    done(nullptr, wire::BAD_ROOM_CONFIG,
         "a map is named by a plain name (letters, digits, '.', '-', '_'; no path): ask "
         "Welcome.maps for the names");
    return;
  }
  if (const RoomFactory::LoadedMap* cached = rooms_factory_.Cached(spec)) {
    Room* room = AddRoom(std::move(spec), *cached, owner, code, error);
    done(room, code, error);
    return;
  }
  // Load on the loader thread; finish on the event loop (the room name may be taken by then).
  std::weak_ptr<bool> alive = alive_;
  asio::post(loader_, [this, alive, owner, spec = std::move(spec), creator = std::move(creator),
                       done = std::move(done)]() mutable {
    std::optional<RoomFactory::LoadedMap> map;
    std::string load_error;
    try {
      map = rooms_factory_.Load(spec, /*from_client=*/true);
    } catch (const std::exception& e) {
      map.reset();
      load_error = e.what();
    }
    asio::post(lobby_, [this, alive, owner, spec = std::move(spec), creator = std::move(creator),
                        done = std::move(done), map = std::move(map),
                        load_error = std::move(load_error)]() mutable {
      if (alive.expired() || shutting_down_) return;
      const auto s = creator.lock();
      if (!s || s->closing()) return;
      if (!map) {
        metrics_.CountMapLoadFailure();
        done(nullptr, wire::BAD_ROOM_CONFIG, load_error);
        return;
      }
      const RoomFactory::LoadedMap& loaded = rooms_factory_.Insert(spec, std::move(*map));
      wire::ErrorCode code = wire::ERROR_NONE;
      std::string error;
      Room* room = nullptr;
      try {
        room = CheckNewRoom(spec, owner, code, error)
                   ? AddRoom(std::move(spec), loaded, owner, code, error)
                   : nullptr;
      } catch (const std::exception& e) {  // the creator always gets an answer
        spdlog::error("{}: creating a room failed: {}", s->label(), e.what());
        room = nullptr;
        code = wire::INTERNAL;
        error = "internal server error while creating the room";
      }
      done(room, code, error);
    });
  });
}

Room* Server::AddRoom(RoomSpec spec, const RoomFactory::LoadedMap& map, ParticipantId creator,
                      wire::ErrorCode& code, std::string& error) {
  // Rooms go to the I/O threads in turn (the first rooms of a config on different threads).
  asio::io_context& context = *room_contexts_[next_context_ % room_contexts_.size()];
  std::shared_ptr<Room> room =
      rooms_factory_.Make(context, std::move(spec), map, creator, code, error);
  if (!room) return nullptr;
  ++next_context_;
  for (RoomObserver* o : room_observers_) room->AddObserver(o);
  std::lock_guard<std::mutex> lock(rooms_mutex_);
  rooms_.push_back(std::move(room));
  return rooms_.back().get();
}

std::vector<wire::RoomInfo> Server::RoomInfos() const {
  std::lock_guard<std::mutex> lock(rooms_mutex_);
  std::vector<wire::RoomInfo> out;
  for (const auto& r : rooms_) out.push_back(r->Info());
  return out;
}

std::vector<std::string> Server::MapNames() const { return rooms_factory_.MapNames(); }

wire::Limits Server::LimitsMessage() const {
  wire::Limits l;
  l.set_max_frame_size(config_.max_frame_size);
  l.set_step_timeout_ms(config_.step_timeout_ms);
  l.set_max_connections(config_.max_connections);
  l.set_max_rooms(config_.max_rooms);
  l.set_max_drones_per_room(config_.max_drones_per_room);
  return l;
}

void Server::Drain(const std::string& reason, std::chrono::milliseconds limit) {
  if (shutting_down_) return;
  drain_.Start(reason, limit);
}

void Server::CloseRoomForDrain(const Room& room, const std::string& reason) {
  std::weak_ptr<bool> alive = alive_;
  room.Run([this, alive, reason](Room& r) {
    if (r.closed() || r.running()) return;  // a running room closes when its episode ends
    const std::string why = "server shutting down: " + reason;
    r.Close(why);
    r.SayGoodbye(why, "server draining");
    asio::post(lobby_, [this, alive, reason] {
      if (!alive.expired()) ShutdownIfDrained(reason);
    });
  });
}

void Server::ShutdownIfDrained(const std::string& reason) {
  if (shutting_down_) return;
  for (const auto& r : rooms_) {
    if (!r->closed()) return;
  }
  Shutdown(reason);
}

void Server::Shutdown(const std::string& reason) {
  if (shutting_down_) return;
  shutting_down_ = true;
  drain_.Cancel();
  spdlog::info("shutting down ({}): saying goodbye to {} client(s)", reason, sessions_.size());
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  accept_backoff_.cancel();
  sweep_timer_.cancel();
  // On each room's strand, before the goodbyes below (posted there after it).
  for (auto& r : rooms_) {
    r->Run([why = "server shutting down: " + reason](Room& room) { room.Close(why); });
  }
  if (http_) http_->Shutdown();
  if (metrics_http_) metrics_http_->Shutdown();
  wire::Envelope bye;
  bye.mutable_goodbye()->set_reason("server shutting down: " + reason);
  const auto sessions = sessions_;
  for (auto& [id, s] : sessions) {
    OnOwnerOf(s, [s, bye] {
      s->Send(bye);
      s->Close("server shutdown");
    });
  }
  // The lobby's loop is kept too, until every session has closed (ReleaseLoopsIfDone): a session
  // leaving its room now is handed back to the lobby, and its handlers must run there.
  keep_.push_back(asio::make_work_guard(io_));
  shutdown_grace_.expires_after(kShutdownGrace);
  std::weak_ptr<bool> alive = alive_;
  shutdown_grace_.async_wait([this, alive](const boost::system::error_code& ec) {
    if (ec || alive.expired() || keep_.empty()) return;
    spdlog::warn("shutdown: {} session(s) still open after {} ms; the I/O threads end anyway",
                 sessions_.size(), kShutdownGrace.count());
    keep_.clear();
  });
  ReleaseLoopsIfDone();
  if (on_shutdown_) on_shutdown_();
}

void Server::ReleaseLoopsIfDone() {
  if (!shutting_down_ || !sessions_.empty() || keep_.empty()) return;
  // Last: the I/O threads end once their sockets are closed and their handlers have run.
  keep_.clear();
  shutdown_grace_.cancel();
}

}  // namespace skylane::server
