#include "server/server.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"

namespace skylane::server {

namespace asio = boost::asio;

Server::Server(asio::io_context& io, ServerConfig config)
    : io_(io), config_(std::move(config)), dispatcher_(*this), acceptor_(io), accept_backoff_(io) {
  if (config_.rooms.empty()) config_.rooms.push_back(DefaultRoom());
  for (const auto& spec : config_.rooms) {
    wire::ErrorCode code;
    std::string error;
    if (CreateRoom(spec, code, error) == nullptr) {
      throw std::runtime_error("room '" + spec.name + "': " + error);
    }
  }
}

Server::~Server() = default;

uint16_t Server::Listen() {
  const auto address = asio::ip::make_address(config_.host);
  const asio::ip::tcp::endpoint endpoint(address, config_.port);
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(asio::ip::tcp::acceptor::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen();
  port_ = acceptor_.local_endpoint().port();
  if (!address.is_loopback()) {
    spdlog::warn("bound to {}, which is not a loopback address: other machines can connect",
                 config_.host);
  }
  spdlog::info("listening on {}:{} ({} room(s), max {} connections, frame limit {} bytes)",
               config_.host, port_, rooms_.size(), config_.max_connections, config_.max_frame_size);
  Accept();
  return port_;
}

void Server::Accept() {
  acceptor_.async_accept([this](const boost::system::error_code& ec, asio::ip::tcp::socket socket) {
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
    auto session = std::make_shared<Session>(
        std::move(socket), dispatcher_, id,
        Session::Limits{config_.max_frame_size, config_.handshake_timeout_ms,
                        config_.max_queued_bytes});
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

void Server::OnSessionClosed(Session& session) { sessions_.erase(session.id()); }

std::shared_ptr<Session> Server::FindSession(const Session& session) const {
  const auto it = sessions_.find(session.id());
  return it == sessions_.end() ? nullptr : it->second;
}

const Map& Server::GetMap(const std::string& name) {
  const auto it = maps_.find(name);
  if (it != maps_.end()) return it->second;
  std::string path = config_.maps_dir + "/" + name + ".json";
  if (!std::filesystem::exists(path)) path = ResolveMapPath(name);
  Map map = LoadMap(path);
  spdlog::info("loaded map {} from {} ({} nodes, {} edges)", name, path, map.graph->NumNodes(),
               map.graph->NumEdges());
  return maps_.emplace(name, std::move(map)).first->second;
}

Room* Server::FindRoom(const std::string& name) {
  for (auto& r : rooms_) {
    if (r->name() == name) return r.get();
  }
  return nullptr;
}

Room* Server::CreateRoom(RoomSpec spec, wire::ErrorCode& code, std::string& error) {
  if (spec.name.empty()) {
    code = wire::BAD_ROOM_CONFIG;
    error = "a room needs a name";
    return nullptr;
  }
  if (FindRoom(spec.name) != nullptr) {
    code = wire::ROOM_EXISTS;
    error = "a room named '" + spec.name + "' exists";
    return nullptr;
  }
  if (rooms_.size() >= config_.max_rooms) {
    code = wire::TOO_MANY_ROOMS;
    error = "the server hosts at most " + std::to_string(config_.max_rooms) + " rooms";
    return nullptr;
  }
  const Map* map = nullptr;
  try {
    map = &GetMap(spec.map);
  } catch (const std::exception& e) {
    code = wire::BAD_ROOM_CONFIG;
    error = "unknown or unreadable map '" + spec.map + "': " + e.what();
    return nullptr;
  }
  const int nodes = map->graph->NumNodes();
  if (spec.num_drones < 1 || spec.num_drones > nodes ||
      spec.num_drones > static_cast<int>(config_.max_drones_per_room)) {
    code = wire::BAD_ROOM_CONFIG;
    error = "num_drones " + std::to_string(spec.num_drones) + " must be in 1.." +
            std::to_string(std::min<int>(nodes, config_.max_drones_per_room)) + " for map '" +
            spec.map + "'";
    return nullptr;
  }
  if (spec.max_steps < 0) {
    code = wire::BAD_ROOM_CONFIG;
    error = "max_steps must be >= 0, got " + std::to_string(spec.max_steps);
    return nullptr;
  }
  if (spec.max_steps == 0) spec.max_steps = DefaultMaxSteps(ShortestPaths(map->graph));
  if (spec.step_timeout_ms == 0) spec.step_timeout_ms = config_.step_timeout_ms;
  rooms_.push_back(std::make_unique<Room>(io_, spec, *map));
  spdlog::info(
      "room {} created: map {}, {} drones, seed {}, vanish_at_goal {}, on_collision {}, max_steps "
      "{}, step timeout {} ms, max episodes {}",
      spec.name, spec.map, spec.num_drones, spec.seed, spec.vanish_at_goal,
      ToString(spec.on_collision), spec.max_steps, spec.step_timeout_ms,
      spec.max_episodes == 0 ? std::string("unlimited") : std::to_string(spec.max_episodes));
  return rooms_.back().get();
}

std::vector<wire::RoomInfo> Server::RoomInfos() const {
  std::vector<wire::RoomInfo> out;
  for (const auto& r : rooms_) out.push_back(r->Info());
  return out;
}

std::vector<std::string> Server::MapNames() const {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(config_.maps_dir, ec)) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

wire::Limits Server::LimitsMessage() const {
  wire::Limits l;
  l.set_max_frame_size(config_.max_frame_size);
  l.set_step_timeout_ms(config_.step_timeout_ms);
  l.set_max_connections(config_.max_connections);
  l.set_max_rooms(config_.max_rooms);
  l.set_max_drones_per_room(config_.max_drones_per_room);
  return l;
}

void Server::Shutdown(const std::string& reason) {
  if (shutting_down_) return;
  shutting_down_ = true;
  spdlog::info("shutting down ({}): saying goodbye to {} client(s)", reason, sessions_.size());
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  accept_backoff_.cancel();
  for (auto& r : rooms_) r->Close("server shutting down: " + reason);
  wire::Envelope bye;
  bye.mutable_goodbye()->set_reason("server shutting down: " + reason);
  const auto sessions = sessions_;
  for (auto& [id, s] : sessions) {
    s->Send(bye);
    s->Close("server shutdown");
  }
}

}  // namespace skylane::server
