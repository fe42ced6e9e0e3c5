// The browser viewer's endpoint: serves the viewer page, GET /rooms, replay files from one
// folder, a WebSocket observer stream of any room's steps (replay-format JSON lines), and the
// probes and metrics (/healthz, /readyz, /metrics; alone on the metrics port: probes_only).
// Everything of it runs on the server's lobby strand (its acceptor, connections and feeds); the
// rooms' observer calls, on the rooms' strands, make their lines there and post them to it.
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/room_observer.h"
#include "server/server_config.h"

namespace skylane::server {

class Server;

// One connection of the endpoint (HTTP or WebSocket), as the server sees it.
class HttpConnection {
 public:
  virtual ~HttpConnection() = default;
  virtual void Stop() = 0;  // closes at once
};

// One WebSocket viewer as the feeds see it: a bounded queue of messages to send.
class HttpViewer : public HttpConnection {
 public:
  // Queues a message; never blocks. A viewer whose queue would pass its cap is dropped (returns
  // false, and it is closed at once).
  virtual bool Push(std::shared_ptr<const std::string> message) = 0;
  // Sends what is queued, then closes.
  virtual void Finish() = 0;
  virtual bool closed() const = 0;
};

// A served response: status, content type and body.
struct HttpReply {
  HttpReply() = default;
  HttpReply(int status_code, std::string type, std::string text)
      : status(status_code), content_type(std::move(type)), body(std::move(text)) {}
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
  std::string file;  // when set, the body is this file, streamed in chunks (`body` is empty)
};

// The path of a request target ("/ws?room=a" -> "/ws") and one query parameter's value,
// percent-decoded ("" when absent) and made valid UTF-8 (bad bytes become U+FFFD).
std::string HttpPath(const std::string& target);
std::string HttpQueryParam(const std::string& target, const std::string& key);

class HttpServer : public RoomObserver {
 public:
  HttpServer(boost::asio::io_context& io, Server& server, HttpConfig config);
  ~HttpServer() override;

  // Binds and listens; returns the bound port. Watches every room of `server` from now on.
  uint16_t Listen();
  uint16_t port() const { return port_; }
  // Closes the acceptor and every connection.
  void Shutdown();
  const HttpConfig& config() const { return config_; }

  // The answer to a GET of `target` (path and query) other than the WebSocket upgrade.
  HttpReply Get(const std::string& target) const;
  // A viewer asks for `room`'s stream: it gets the header (the map) and the running episode so
  // far, then every step. Returns an error message when there is no such room.
  std::optional<std::string> Subscribe(const std::string& room,
                                       const std::shared_ptr<HttpViewer>& viewer);
  // A slot for streaming a replay file (one of max_replay_streams, all connections together),
  // held until the response is sent; nullptr when every slot is taken.
  std::shared_ptr<void> AcquireReplayStream();
  uint32_t replay_streams() const { return *replay_streams_; }
  // A viewer's message: {"record": N} records the room's next N episodes (at most
  // kMaxRequestedEpisodes) into a new file of replay_dir; returns the answer to send, if any.
  std::optional<std::string> OnViewerMessage(const std::string& room, const std::string& text);
  static constexpr int kMaxRequestedEpisodes = 100;

  // Connection accounting (HTTP and WebSocket together; max_connections is checked on accept).
  void Register(const std::shared_ptr<HttpConnection>& connection);
  void CountDropped() { ++viewers_dropped_; }

  uint64_t viewers_dropped() const { return viewers_dropped_.load(); }
  std::size_t num_viewers(const std::string& room) const;
  std::size_t num_connections() const;

  // RoomObserver
  void OnRoomEpisodeStart(const Room& room, uint64_t episode, const Task& task) override;
  void OnRoomStep(const Room& room, const std::vector<NodeId>& applied,
                  const StepResult& result) override;
  void OnRoomEpisodeEnd(const Room& room, uint64_t episode, bool aborted) override;
  void OnRoomClosed(const Room& room, const std::string& reason) override;

 private:
  struct Viewer {
    std::weak_ptr<HttpViewer> viewer;
    bool waiting = false;  // joined when the episode's start was no longer kept: from the next one
  };
  // A room's stream: the header line, the running episode's lines (while within the cap), and
  // the viewers.
  struct Feed {
    std::shared_ptr<const std::string> header;
    bool running = false;  // an episode's start line came and its end line not yet
    std::vector<std::shared_ptr<const std::string>> episode;
    uint64_t episode_bytes = 0;
    bool episode_complete = false;  // `episode` holds the running episode from its start
    std::vector<Viewer> viewers;
  };
  Feed& FeedOf(const Room& room);
  // From a room's strand: runs `f` on the lobby with the room's feed (unless shut down by then).
  template <class F>
  void OnLobby(const Room& room, F f);
  // Pushes to every viewer not waiting; drops the closed ones.
  void Publish(Feed& feed, const std::string& line, bool keep);
  void Accept();
  HttpReply Rooms() const;
  HttpReply Replays() const;
  HttpReply ReplayFile(const std::string& name) const;
  HttpReply StaticFile(const std::string& file, const std::string& type) const;

  boost::asio::io_context& io_;
  Server& server_;
  HttpConfig config_;
  boost::asio::ip::tcp::acceptor acceptor_;
  uint16_t port_ = 0;
  bool shutting_down_ = false;
  std::atomic<uint64_t> viewers_dropped_{0};  // read by tests from other threads
  std::map<std::string, Feed> feeds_;         // by room name
  // Recordings viewers asked for, by room name (one at a time per room).
  std::map<std::string, std::unique_ptr<RoomObserver>> recordings_;
  uint32_t viewer_recordings_ = 0;  // files viewers started, against max_viewer_recordings
  std::shared_ptr<std::atomic<uint64_t>> recording_bytes_left_;  // of max_viewer_recording_bytes
  std::map<std::string, int> next_recording_index_;
  std::shared_ptr<uint32_t> replay_streams_ =
      std::make_shared<uint32_t>(0);  // slots taken  // by room: where the free-name search resumes
  std::vector<std::weak_ptr<HttpConnection>> connections_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace skylane::server
