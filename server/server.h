// The skylane daemon: accepts connections, owns the sessions, the maps and the rooms.
#pragma once

#include <boost/asio.hpp>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/maps/map.h"
#include "server/dispatcher.h"
#include "server/room.h"
#include "server/server_config.h"
#include "server/session.h"

namespace skylane::server {

class Server {
 public:
  // Loads the maps of the configured rooms and creates them; throws on a bad config.
  Server(boost::asio::io_context& io, ServerConfig config);
  ~Server();

  // Binds and listens; returns the bound port (the chosen one when config.port == 0).
  uint16_t Listen();
  uint16_t port() const { return port_; }
  // Says Goodbye to every client, closes the rooms and the acceptor; the io_context then runs
  // out of work (sockets are force-closed after 2 s at the latest).
  void Shutdown(const std::string& reason);
  bool shutting_down() const { return shutting_down_; }

  const ServerConfig& config() const { return config_; }
  Room* FindRoom(const std::string& name);
  // Creates a room; on failure returns nullptr and sets `code` and `error`.
  Room* CreateRoom(RoomSpec spec, wire::ErrorCode& code, std::string& error);
  std::vector<wire::RoomInfo> RoomInfos() const;
  std::vector<std::string> MapNames() const;
  wire::Limits LimitsMessage() const;
  std::shared_ptr<Session> FindSession(const Session& session) const;
  std::size_t NumSessions() const { return sessions_.size(); }
  void OnSessionClosed(Session& session);

 private:
  void Accept();
  const Map& GetMap(const std::string& name);  // loads once; throws MapError

  boost::asio::io_context& io_;
  ServerConfig config_;
  Dispatcher dispatcher_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer accept_backoff_;
  uint16_t port_ = 0;
  uint64_t next_session_id_ = 1;
  bool shutting_down_ = false;
  std::map<uint64_t, std::shared_ptr<Session>> sessions_;
  std::map<std::string, Map> maps_;
  std::vector<std::unique_ptr<Room>> rooms_;
};

}  // namespace skylane::server
