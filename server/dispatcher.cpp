#include "server/dispatcher.h"

#include <google/protobuf/arena.h>
#include <spdlog/spdlog.h>

#include <cstddef>

#include "proto/messages.h"
#include "server/room.h"
#include "server/server.h"

namespace skylane::server {

void Dispatcher::Reject(Session& session, wire::ErrorCode code, const std::string& message,
                        bool fatal) {
  session.SendError(code, message, fatal);
}

void Dispatcher::OnFramingError(Session& session, wire::ErrorCode code,
                                const std::string& message) {
  Reject(session, code, message, /*fatal=*/true);
}

void Dispatcher::OnHandshakeTimeout(Session& session) {
  Reject(session, wire::HANDSHAKE_TIMEOUT,
         "no Hello within " + std::to_string(server_.config().handshake_timeout_ms) + " ms", true);
}

void Dispatcher::OnClosed(Session& session, const std::string& reason) {
  if (Room* room = session.room()) {
    room->Leave(session, reason);
    session.SetRoom(nullptr);
  }
  spdlog::info("connection {} closed: {}", session.label(), reason);
  server_.OnSessionClosed(session);
}

namespace {

// The first block of the arena each incoming frame is parsed on: a step's Action (and most
// lobby messages) fit, so parsing allocates nothing on the hot path. One per thread.
constexpr std::size_t kParseArenaBytes = 4096;

}  // namespace

void Dispatcher::OnFrame(Session& session, std::string_view payload) {
  alignas(std::max_align_t) thread_local char arena_block[kParseArenaBytes];
  thread_local bool arena_in_use = false;
  // A frame handled inside another's handling (never today) gets a heap arena of its own.
  const bool use_block = !arena_in_use;
  google::protobuf::ArenaOptions options;
  if (use_block) {
    options.initial_block = arena_block;
    options.initial_block_size = sizeof arena_block;
    arena_in_use = true;
  }
  struct Release {
    bool active;
    ~Release() {
      if (active) arena_in_use = false;
    }
  } release{use_block};
  google::protobuf::Arena arena(options);
  wire::Envelope& message = *google::protobuf::Arena::CreateMessage<wire::Envelope>(&arena);
  if (!message.ParseFromArray(payload.data(), static_cast<int>(payload.size())) ||
      message.body_case() == wire::Envelope::BODY_NOT_SET) {
    const int bad = session.CountBadFrame();
    const bool fatal =
        !session.handshaken() || bad > static_cast<int>(server_.config().max_bad_frames);
    Reject(session, wire::MALFORMED_FRAME,
           "a frame of " + std::to_string(payload.size()) +
               " bytes is not a valid skylane.wire.Envelope" +
               (message.body_case() == wire::Envelope::BODY_NOT_SET ? " (no message set)" : "") +
               (fatal && session.handshaken() ? "; too many invalid frames" : ""),
           fatal);
    return;
  }
  try {
    Handle(session, message);
  } catch (const std::exception& e) {
    spdlog::error("{}: internal error handling {}: {}", session.label(),
                  message.GetDescriptor()->FindFieldByNumber(message.body_case())->name(),
                  e.what());
    session.SendError(wire::INTERNAL, std::string("internal server error: ") + e.what());
  }
}

void Dispatcher::HandleHello(Session& session, const wire::Hello& hello) {
  if (session.handshaken()) {
    Reject(session, wire::HANDSHAKE_REQUIRED, "a second Hello is not allowed", false);
    return;
  }
  if (hello.protocol_major() != wire::kProtocolMajor) {
    Reject(session, wire::VERSION_MISMATCH,
           "protocol major " + std::to_string(hello.protocol_major()) +
               " is not supported; this server speaks " + std::to_string(wire::kProtocolMajor) +
               "." + std::to_string(wire::kProtocolMinor),
           true);
    return;
  }
  // At most 64 bytes, cut at a UTF-8 character boundary (the name goes into proto strings).
  std::size_t cut = std::min<std::size_t>(hello.client_name().size(), 64);
  while (cut > 0 && cut < hello.client_name().size() &&
         (static_cast<unsigned char>(hello.client_name()[cut]) & 0xC0) == 0x80) {
    --cut;
  }
  std::string name = hello.client_name().substr(0, cut);
  if (name.empty()) name = "client" + std::to_string(session.id());
  const wire::Role role = hello.role() == wire::ROLE_UNSPECIFIED ? wire::ROLE_DRONE : hello.role();
  session.SetHandshake(name, role, hello.protocol_minor());
  spdlog::info("connection {} is {} ({}), protocol {}.{}", session.id(), name,
               wire::Role_Name(role), hello.protocol_major(), hello.protocol_minor());
  wire::Envelope env;
  auto* w = env.mutable_welcome();
  w->set_protocol_major(wire::kProtocolMajor);
  w->set_protocol_minor(wire::kProtocolMinor);
  w->set_server_name(server_.config().name);
  w->set_session_id(session.id());
  *w->mutable_limits() = server_.LimitsMessage();
  for (auto& info : server_.RoomInfos()) *w->add_rooms() = info;
  for (auto& m : server_.MapNames()) w->add_maps(m);
  session.Send(env);
}

namespace {

void SendJoined(Session& session, Room& room) {
  wire::Envelope env;
  *env.mutable_room_joined()->mutable_room() = room.Info();
  *env.mutable_room_joined()->mutable_map() = room.map_message();
  session.Send(env);
}

std::string OpenRoomNames(const Server& server) {
  std::string names;
  for (const auto& info : server.RoomInfos()) {
    if (info.closed()) continue;
    names += (names.empty() ? "" : ", ") + info.config().name();
  }
  return names.empty() ? "none" : names;
}

}  // namespace

// On the lobby: `session` (in no room) moves to `room`'s strand, where it joins and gets
// RoomJoined before any of its later frames is handled. A room closed by then refuses it, and the
// session goes back to the lobby.
void Dispatcher::MoveIntoRoom(const std::shared_ptr<Session>& session, Room& room) {
  std::weak_ptr<Session> weak = session;
  const std::shared_ptr<Room> target = room.shared_from_this();
  session->HandOver(room.strand(), [this, weak, target] {
    const auto s = weak.lock();
    if (!s || s->closing()) return;  // it closed on the way (and left no room)
    if (target->closed()) {
      Reject(*s, wire::UNKNOWN_ROOM,
             "no open room named '" + target->name() + "' (open rooms: " + OpenRoomNames(server_) +
                 ")",
             false);
      s->HandOver(server_.lobby(), nullptr);
      return;
    }
    target->Join(s);
    s->SetRoom(target.get());
    SendJoined(*s, *target);
  });
}

void Dispatcher::Handle(Session& session, const wire::Envelope& m) {
  using E = wire::Envelope;
  if (m.body_case() == E::kHello) {
    HandleHello(session, m.hello());
    return;
  }
  if (!session.handshaken()) {
    Reject(session, wire::HANDSHAKE_REQUIRED,
           "the first message must be Hello (got " +
               m.GetDescriptor()->FindFieldByNumber(m.body_case())->name() + ")",
           true);
    return;
  }
  Room* room = session.room();
  switch (m.body_case()) {
    case E::kListRooms: {
      wire::Envelope env;
      for (auto& info : server_.RoomInfos()) *env.mutable_room_list()->add_rooms() = info;
      session.Send(env);
      return;
    }
    case E::kCreateRoom:
    case E::kJoinRoom: {
      if (room != nullptr) {
        Reject(session, wire::UNEXPECTED_MESSAGE,
               "already in room '" + room->name() + "'; send LeaveRoom first", false);
        return;
      }
      if (session.creating_room()) {
        Reject(session, wire::UNEXPECTED_MESSAGE,
               "a CreateRoom of yours is still in progress; wait for its answer", false);
        return;
      }
      auto shared = server_.FindSession(session);
      if (!shared) return;
      if (m.body_case() == E::kCreateRoom) {
        session.SetCreatingRoom(true);
        std::weak_ptr<Session> weak = shared;
        try {
          server_.RequestRoom(
              wire::FromWire(m.create_room().config()), weak,
              [this, weak](Room* target, wire::ErrorCode code, const std::string& error) {
                const auto s = weak.lock();
                if (!s) return;
                s->SetCreatingRoom(false);
                s->Touch();  // the answer starts a new idle period
                if (target == nullptr) {
                  Reject(*s, code, "cannot create room: " + error, false);
                  return;
                }
                MoveIntoRoom(s, *target);
              });
        } catch (...) {
          session.SetCreatingRoom(false);  // a failure never leaves the request pending
          throw;
        }
        return;
      }
      if (server_.draining()) {
        Reject(session, wire::NOT_ALLOWED,
               "the server is draining (shutting down): it takes no new joins; use another "
               "server",
               false);
        return;
      }
      Room* target = server_.FindRoom(m.join_room().room());
      if (target == nullptr || target->closed()) {
        Reject(session, wire::UNKNOWN_ROOM,
               "no open room named '" + m.join_room().room() +
                   "' (open rooms: " + OpenRoomNames(server_) + ")",
               false);
        return;
      }
      MoveIntoRoom(shared, *target);
      return;
    }
    case E::kLeaveRoom: {
      if (room == nullptr) {
        Reject(session, wire::NOT_IN_ROOM, "LeaveRoom outside a room", false);
        return;
      }
      const std::string name = room->name();
      room->Leave(session, "left");
      session.SetRoom(nullptr);
      wire::Envelope env;
      env.mutable_room_left()->set_room(name);
      session.Send(env);
      session.HandOver(server_.lobby(), nullptr);  // its next frames are the lobby's
      return;
    }
    case E::kGoodbye:
      session.Close("client said goodbye: " + m.goodbye().reason());
      return;
    default:
      break;
  }
  if (room == nullptr) {
    switch (m.body_case()) {
      case E::kClaimDrones:
      case E::kReleaseDrones:
      case E::kSwarmResync:
      case E::kAction:
      case E::kPolicyUpdate:
      case E::kPolicyReport:
        Reject(session, wire::NOT_IN_ROOM,
               m.GetDescriptor()->FindFieldByNumber(m.body_case())->name() +
                   " needs a room: send JoinRoom or CreateRoom first",
               false);
        return;
      default:
        break;
    }
  }
  switch (m.body_case()) {
    case E::kClaimDrones:
      if (session.role() == wire::ROLE_OBSERVER) {
        Reject(session, wire::UNEXPECTED_MESSAGE, "observers cannot claim drones", false);
        return;
      }
      if (server_.draining() && !room->running()) {  // a claim would start a new episode
        Reject(session, wire::NOT_ALLOWED,
               "the server is draining (shutting down): it starts no new episode; use another "
               "server",
               false);
        return;
      }
      room->Claim(session, m.claim_drones());
      return;
    case E::kReleaseDrones:
      room->Release(session, m.release_drones());
      return;
    case E::kSwarmResync:
      room->Resync(session);
      return;
    case E::kAction:
      room->OnAction(session, m.action());
      return;
    case E::kPolicyUpdate:
      room->RelayPolicyUpdate(session, m.policy_update());
      return;
    case E::kPolicyReport:
      room->RelayPolicyReport(session, m.policy_report());
      return;
    default:
      Reject(session, wire::UNEXPECTED_MESSAGE,
             m.GetDescriptor()->FindFieldByNumber(m.body_case())->name() +
                 " is a server-to-client message",
             false);
      return;
  }
}

}  // namespace skylane::server
