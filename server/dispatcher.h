// Routes each decoded Envelope of a session to the lobby (handshake, rooms) or to its room.
#pragma once

#include <memory>
#include <string_view>

#include "server/session.h"

namespace skylane::server {

class Room;
class Server;

class Dispatcher {
 public:
  explicit Dispatcher(Server& server) : server_(server) {}

  // One complete frame payload from a session (not yet parsed).
  void OnFrame(Session& session, std::string_view payload);
  // The stream violated the framing (oversized length, stream ended inside a frame).
  void OnFramingError(Session& session, wire::ErrorCode code, const std::string& message);
  void OnHandshakeTimeout(Session& session);
  // The connection is gone (after any reason); releases the session's drones.
  void OnClosed(Session& session, const std::string& reason);

 private:
  void Handle(Session& session, const wire::Envelope& message);
  void HandleHello(Session& session, const wire::Hello& hello);
  void Reject(Session& session, wire::ErrorCode code, const std::string& message, bool fatal);
  void MoveIntoRoom(const std::shared_ptr<Session>& session, Room& room);

  Server& server_;
};

}  // namespace skylane::server
