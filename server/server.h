// The skylane daemon: accepts connections, owns the sessions and the rooms (made by its room
// factory, which keeps the maps). Its own state (sessions, the room table, the acceptor, sweep,
// drain, the HTTP endpoints) lives on the lobby strand; each room runs on its own strand, so rooms
// step at the same time when the io_context runs on several threads (docs/PROTOCOL.md §4).
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "common/maps/map.h"
#include "server/dispatcher.h"
#include "server/drain.h"
#include "server/map_catalog.h"
#include "server/room.h"
#include "server/room_factory.h"
#include "server/room_observer.h"
#include "server/server_config.h"
#include "server/server_metrics.h"
#include "server/session.h"
#include "server/strand.h"

namespace skylane::server {

class HttpServer;

class Server {
 public:
  // Loads the maps of the configured rooms and creates them; throws on a bad config. The public
  // members below are for the lobby strand (post there: lobby()) unless they say otherwise.
  // `io` runs the lobby; rooms are placed on `room_contexts` in turn (IoPool::contexts(), one
  // thread each; empty: on `io`). The others are kept running until Shutdown.
  Server(boost::asio::io_context& io, ServerConfig config,
         std::vector<boost::asio::io_context*> room_contexts = {});
  ~Server();  // waits for a map load in progress (bounded by the file size cap)

  // Binds and listens; returns the bound port (the chosen one when config.port == 0). Also
  // starts the viewer's HTTP endpoint when config.http.port >= 0, and the probes-and-metrics
  // endpoint when config.metrics.port >= 0.
  uint16_t Listen();
  uint16_t port() const { return port_; }
  // The strand of the lobby: sessions in no room, the room table, the HTTP endpoints, the drain.
  const Strand& lobby() const { return lobby_; }
  // The HTTP endpoint's bound port (0 when there is none) and the endpoint itself.
  uint16_t http_port() const;
  HttpServer* http() const { return http_.get(); }
  // The metrics endpoint's bound port (0 when there is none).
  uint16_t metrics_port() const;
  // Every room, present and future, calls `observer` (which must be removed before it dies).
  void AddRoomObserver(RoomObserver* observer);
  void RemoveRoomObserver(RoomObserver* observer);
  std::vector<const Room*> Rooms() const;  // any thread (the pointers: while on the lobby)
  // Says Goodbye to every client, closes the rooms and the acceptor; the io_context then runs
  // out of work (sockets are force-closed after 2 s at the latest).
  void Shutdown(const std::string& reason);
  bool shutting_down() const { return shutting_down_; }  // any thread
  // The graceful drain (SIGTERM): not ready from now on, new rooms and joins refused
  // (NOT_ALLOWED), no new episode; each room closes once its running episode ends and its members
  // get a Goodbye; Shutdown(reason) once no room is open, or after `limit` (0: at once).
  void Drain(const std::string& reason, std::chrono::milliseconds limit);
  bool draining() const { return drain_.active(); }  // any thread
  const class Drain& drain() const { return drain_; }
  // Closes a room while draining, on its strand, unless an episode runs there by then (it closes
  // when that ends), and tells its members goodbye; then checks whether the drain is done.
  void CloseRoomForDrain(const Room& room, const std::string& reason);
  // Shuts down while draining once every room is closed.
  void ShutdownIfDrained(const std::string& reason);
  // Runs once Shutdown has begun (e.g. to stop waiting for signals).
  void OnShutdown(std::function<void()> hook) { on_shutdown_ = std::move(hook); }
  // Ready: the configured rooms' maps are loaded (the constructor did), listening, not draining.
  bool ready() const { return listening_ && !draining() && !shutting_down_; }
  // The bodies of /readyz and /metrics.
  std::string ReadinessText() const;
  std::string MetricsText() const { return metrics_.Text(*this); }
  const ServerMetrics& metrics() const { return metrics_; }

  const ServerConfig& config() const { return config_; }
  Room* FindRoom(const std::string& name);
  // Creates a room from the config (the map may be a path or a name); on failure returns nullptr
  // and sets `code` and `error`. Blocking file I/O: only at start-up.
  Room* CreateRoom(RoomSpec spec, wire::ErrorCode& code, std::string& error);
  // A client's CreateRoom: the map is a plain name from the maps folder, loaded (once) on the
  // loader thread, never on the event loop. `done` runs on the event loop with the new room, or
  // nullptr with the error code and a message fit for the wire; it does not run when `creator`
  // is gone or closing by then (and no room is created).
  using RoomDone = std::function<void(Room*, wire::ErrorCode, const std::string&)>;
  void RequestRoom(RoomSpec spec, std::weak_ptr<Session> creator, RoomDone done);
  // Rooms a client created and that are not closed.
  int RoomsOwnedBy(ParticipantId client) const;
  uint64_t buffered_bytes() const { return buffered_total_; }  // any thread
  std::vector<wire::RoomInfo> RoomInfos() const;               // any thread
  std::vector<std::string> MapNames() const;
  wire::Limits LimitsMessage() const;
  std::shared_ptr<Session> FindSession(const Session& session) const;
  std::size_t NumSessions() const { return sessions_.size(); }
  // Any thread: the session is gone (it leaves the session table on the lobby).
  void OnSessionClosed(Session& session);
  // Runs `f` on the strand that owns `session`: at once when that is the lobby (the caller's).
  void OnOwnerOf(const std::shared_ptr<Session>& session, std::function<void()> f);

 private:
  void Accept();
  // Name, uniqueness, room-count and per-client quota checks that need no map.
  bool CheckNewRoom(const RoomSpec& spec, ParticipantId creator, wire::ErrorCode& code,
                    std::string& error) const;
  // Builds the room through the factory and keeps it (observers attached).
  Room* AddRoom(RoomSpec spec, const RoomFactory::LoadedMap& map, ParticipantId creator,
                wire::ErrorCode& code, std::string& error);
  // Periodic checks: idle clients, overdue frames, clients' rooms left empty.
  void StartSweep();
  void Sweep();
  // A client's room found empty: on its strand, closes it if still empty, then drops it here.
  void RemoveIfEmpty(const std::shared_ptr<Room>& room, const std::string& reason);
  void ReleaseLoopsIfDone();  // lobby: after Shutdown, once no session is left
  std::chrono::milliseconds SweepPeriod() const;

  boost::asio::io_context& io_;
  Strand lobby_;
  std::vector<boost::asio::io_context*> room_contexts_;
  std::size_t next_context_ = 0;  // where the next room goes
  std::vector<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> keep_;
  ServerConfig config_;
  Dispatcher dispatcher_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer accept_backoff_;
  boost::asio::steady_timer sweep_timer_;
  // After Shutdown: the loops are kept running until the last session is gone (a session handed
  // to a loop that had already ended would never run its handlers, and they would be destroyed
  // after the server they point into), or until this grace timer fires.
  boost::asio::steady_timer shutdown_grace_;
  std::atomic<uint64_t> buffered_total_{0};  // before sessions_: they give their share back
  uint16_t port_ = 0;
  uint64_t next_session_id_ = 1;
  std::atomic<bool> shutting_down_{false};
  bool listening_ = false;
  std::function<void()> on_shutdown_;
  // Before the rooms: they call these observers, and are destroyed first.
  ServerMetrics metrics_;
  class Drain drain_;
  std::map<uint64_t, std::shared_ptr<Session>> sessions_;
  RoomFactory rooms_factory_;  // the maps rooms name, and how a room is made
  // The room table: changed on the lobby under rooms_mutex_, which other threads' reads take.
  mutable std::mutex rooms_mutex_;
  std::vector<std::shared_ptr<Room>> rooms_;
  std::map<const Room*, std::chrono::steady_clock::time_point> empty_since_;  // clients' rooms
  std::map<const Room*, bool> removing_;  // RemoveIfEmpty asked and not answered yet
  std::vector<RoomObserver*> room_observers_;
  std::unique_ptr<HttpServer> http_;
  std::unique_ptr<HttpServer> metrics_http_;  // --metrics-port: probes and /metrics only
  std::vector<std::unique_ptr<RoomObserver>> recorders_;  // rooms with "record" in the config
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
  boost::asio::thread_pool loader_{1};  // loads maps clients name; last member: joined first
};

}  // namespace skylane::server
