#include "client/client.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>

#include <algorithm>
#include <array>
#include <boost/asio.hpp>
#include <cerrno>
#include <cstring>

#include "client/policy_guard.h"
#include "proto/wire.h"

namespace skylane::client {

namespace asio = boost::asio;

const char* ToString(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kConnection:
      return "connection";
    case ErrorKind::kServer:
      return "server";
    case ErrorKind::kProtocol:
      return "protocol";
    case ErrorKind::kTimeout:
      return "timeout";
    case ErrorKind::kClosed:
      return "closed";
  }
  return "?";
}

ClientError::ClientError(ErrorKind kind, std::string message, wire::ErrorCode code)
    : std::runtime_error(std::move(message)), kind_(kind), code_(code) {}

struct Client::Socket {
  asio::io_context io;
  asio::ip::tcp::socket socket{io};
};

Client::Client(ClientOptions options)
    : options_(std::move(options)), decoder_(options_.max_frame_size) {}

Client::Client(const std::string& name, wire::Role role)
    : Client([&] {
        ClientOptions o;
        o.name = name;
        o.role = role;
        return o;
      }()) {}

Client::~Client() { Close(); }
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

bool Client::connected() const { return socket_ && socket_->socket.is_open(); }

const wire::Welcome& Client::Connect(const std::string& host, uint16_t port) {
  ConnectRaw(host, port);
  wire::Envelope hello;
  auto* h = hello.mutable_hello();
  h->set_protocol_major(wire::kProtocolMajor);
  h->set_protocol_minor(options_.protocol_minor);
  h->set_client_name(options_.name);
  h->set_role(options_.role);
  Send(hello);
  welcome_ = AwaitReply(wire::Envelope::kWelcome).welcome();
  return welcome_;
}

void Client::ShutdownSend() {
  if (!connected()) return;
  boost::system::error_code ignored;
  socket_->socket.shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
}

void Client::ConnectRaw(const std::string& host, uint16_t port) {
  socket_ = std::make_unique<Socket>();
  peer_ = host + ":" + std::to_string(port);
  decoder_ = FrameDecoder(options_.max_frame_size);
  backlog_.clear();
  outbox_.clear();
  ready_.clear();
  swarm_ = wire::SwarmState{};
  held_result_.reset();
  resync_sent_ = false;
  boost::system::error_code ec;
  asio::ip::tcp::resolver resolver(socket_->io);
  const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
  if (!ec) asio::connect(socket_->socket, endpoints, ec);
  if (ec) {
    socket_.reset();
    throw ClientError(ErrorKind::kConnection, "cannot connect to " + host + ":" +
                                                  std::to_string(port) + ": " + ec.message());
  }
  socket_->socket.set_option(asio::ip::tcp::no_delay(true), ec);
}

void Client::WriteAll(std::string_view first, std::string_view second) {
  if (!connected()) throw ClientError(ErrorKind::kClosed, "not connected");
  if (options_.stall_timeout.count() <= 0) {
    boost::system::error_code ec;
    const std::array<asio::const_buffer, 2> buffers{asio::buffer(first.data(), first.size()),
                                                    asio::buffer(second.data(), second.size())};
    asio::write(socket_->socket, buffers, ec);  // one gathered write
    if (ec) throw ClientError(ErrorKind::kConnection, "send failed: " + ec.message());
    return;
  }
  // The same gathered write without blocking, waiting at most stall_timeout for each progress.
  const int fd = socket_->socket.native_handle();
  std::array<iovec, 2> iov{iovec{const_cast<char*>(first.data()), first.size()},
                           iovec{const_cast<char*>(second.data()), second.size()}};
  size_t at = 0;  // the first buffer with bytes left
  while (true) {
    while (at < iov.size() && iov[at].iov_len == 0) ++at;
    if (at == iov.size()) return;
    msghdr msg{};
    msg.msg_iov = &iov[at];
    msg.msg_iovlen = iov.size() - at;
    const ssize_t sent = ::sendmsg(fd, &msg, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (sent >= 0) {
      for (size_t left = static_cast<size_t>(sent); left > 0;) {
        const size_t take = std::min(left, iov[at].iov_len);
        iov[at].iov_base = static_cast<char*>(iov[at].iov_base) + take;
        iov[at].iov_len -= take;
        left -= take;
        if (iov[at].iov_len == 0) ++at;
      }
      continue;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      throw ClientError(ErrorKind::kConnection,
                        "send to " + peer_ + " failed: " + std::strerror(errno));
    }
    pollfd pfd{fd, POLLOUT, 0};
    const int ready = ::poll(
        &pfd, 1, static_cast<int>(std::min<int64_t>(options_.stall_timeout.count(), 1 << 30)));
    if (ready == 0) {
      throw ClientError(ErrorKind::kTimeout,
                        "the server " + peer_ + " took no byte of a message within " +
                            std::to_string(options_.stall_timeout.count()) + " ms");
    }
    if (ready < 0 && errno != EINTR) {
      throw ClientError(ErrorKind::kConnection,
                        "poll on " + peer_ + " failed: " + std::strerror(errno));
    }
  }
}

void Client::SendRaw(std::string_view bytes) {
  const std::string held = std::move(outbox_);
  outbox_.clear();
  WriteAll(held, bytes);
}

void Client::Flush() {
  if (outbox_.empty()) return;
  SendRaw({});
}

void Client::Send(const wire::Envelope& message) {
  std::string payload;
  message.SerializeToString(&payload);
  SendRaw(EncodeFrame(payload));
}

std::optional<wire::Envelope> Client::Receive(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::string payload;
  while (true) {
    const auto status = decoder_.Next(payload);
    if (status == FrameDecoder::Status::kFrame) {
      wire::Envelope env;
      if (!env.ParseFromString(payload)) {
        throw ClientError(ErrorKind::kProtocol, "the server sent an invalid Envelope of " +
                                                    std::to_string(payload.size()) + " bytes");
      }
      return env;
    }
    if (status == FrameDecoder::Status::kOversized) {
      throw ClientError(ErrorKind::kProtocol, "the server sent a frame of " +
                                                  std::to_string(decoder_.bad_length()) +
                                                  " bytes, above this client's limit");
    }
    if (!connected()) throw ClientError(ErrorKind::kClosed, "not connected");
    Flush();  // held actions leave before we wait for the answer to them
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    char buffer[16384];
    if (options_.busy_poll.count() > 0) {
      const int fd = socket_->socket.native_handle();
      const auto spin_end = std::chrono::steady_clock::now() + options_.busy_poll;
      ssize_t got = -1;
      do {
        got = ::recv(fd, buffer, sizeof buffer, MSG_DONTWAIT);
      } while (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) &&
               std::chrono::steady_clock::now() < spin_end);
      if (got > 0) {
        decoder_.Feed(buffer, static_cast<std::size_t>(got));
        continue;
      }
      // 0 (end of stream) or an error: the blocking read below reports it.
    }
    pollfd pfd{socket_->socket.native_handle(), POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(std::min<int64_t>(left.count(), 1 << 30)));
    if (ready == 0) return std::nullopt;
    if (ready < 0 && errno == EINTR) continue;
    boost::system::error_code ec;
    const std::size_t n = socket_->socket.read_some(asio::buffer(buffer), ec);
    if (ec) {
      Close();
      if (ec == asio::error::eof) {
        throw ClientError(ErrorKind::kClosed, "the server closed the connection" +
                                                  (end_reason_.empty() ? "" : ": " + end_reason_));
      }
      throw ClientError(ErrorKind::kConnection, "receive failed: " + ec.message());
    }
    decoder_.Feed(buffer, n);
  }
}

namespace {

bool IsAsyncError(wire::ErrorCode code) {
  // Warnings about the lockstep: they never answer a request.
  return code == wire::STEP_TIMEOUT || code == wire::STALE_ACTION ||
         code == wire::DUPLICATE_ACTION || code == wire::INVALID_NODE;
}

}  // namespace

wire::Envelope Client::AwaitReply(wire::Envelope::BodyCase expected) {
  const auto deadline = std::chrono::steady_clock::now() + options_.reply_timeout;
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    auto env = Receive(std::max(left, std::chrono::milliseconds(0)));
    if (!env) {
      throw ClientError(
          ErrorKind::kTimeout,
          "no " + std::string(wire::Envelope::descriptor()->FindFieldByNumber(expected)->name()) +
              " from the server " + peer_ + " within " +
              std::to_string(options_.reply_timeout.count()) + " ms");
    }
    if (env->body_case() == expected) return *env;
    if (env->has_error() && (env->error().fatal() || !IsAsyncError(env->error().code()))) {
      throw ClientError(ErrorKind::kServer,
                        wire::ErrorCode_Name(env->error().code()) + ": " + env->error().message(),
                        env->error().code());
    }
    if (env->has_goodbye()) {
      end_reason_ = env->goodbye().reason();
      throw ClientError(ErrorKind::kClosed, "server said goodbye: " + end_reason_);
    }
    backlog_.push_back(std::move(*env));
  }
}

RoomHandle Client::MakeRoom(const wire::RoomJoined& joined) {
  RoomHandle room;
  room.info = joined.room();
  room.map = joined.map();
  num_nodes_ = joined.map().nodes_size();
  try {
    room.graph = wire::GraphFromWire(joined.map());
  } catch (const std::exception& e) {
    throw ClientError(ErrorKind::kProtocol, std::string("bad map from the server: ") + e.what());
  }
  ended_ = false;
  end_reason_.clear();
  return room;
}

RoomHandle Client::Join(const std::string& room) {
  wire::Envelope env;
  env.mutable_join_room()->set_room(room);
  Send(env);
  return MakeRoom(AwaitReply(wire::Envelope::kRoomJoined).room_joined());
}

RoomHandle Client::Create(const wire::RoomConfig& config) {
  wire::Envelope env;
  *env.mutable_create_room()->mutable_config() = config;
  Send(env);
  return MakeRoom(AwaitReply(wire::Envelope::kRoomJoined).room_joined());
}

std::vector<wire::RoomInfo> Client::ListRooms() {
  wire::Envelope env;
  env.mutable_list_rooms();
  Send(env);
  const auto reply = AwaitReply(wire::Envelope::kRoomList);
  return {reply.room_list().rooms().begin(), reply.room_list().rooms().end()};
}

void Client::SetClaimMode(wire::ClaimDrones* claim) const {
  if (options_.protocol_minor >= 4 && welcome_.protocol_minor() >= 4) {
    claim->set_observations(options_.observations);
  }
}

std::vector<DroneId> Client::Claim(int count) {
  wire::Envelope env;
  env.mutable_claim_drones()->set_count(count);
  SetClaimMode(env.mutable_claim_drones());
  Send(env);
  const auto reply = AwaitReply(wire::Envelope::kClaimed);
  drones_.assign(reply.claimed().drones().begin(), reply.claimed().drones().end());
  return drones_;
}

std::vector<DroneId> Client::ClaimIds(const std::vector<DroneId>& ids) {
  wire::Envelope env;
  for (DroneId d : ids) env.mutable_claim_drones()->add_drones(d);
  SetClaimMode(env.mutable_claim_drones());
  Send(env);
  const auto reply = AwaitReply(wire::Envelope::kClaimed);
  drones_.assign(reply.claimed().drones().begin(), reply.claimed().drones().end());
  return drones_;
}

bool Client::Dispatch(const wire::Envelope& m) {
  switch (m.body_case()) {
    case wire::Envelope::kEpisodeStart:
      if (on_episode_start) on_episode_start(m.episode_start());
      return false;
    case wire::Envelope::kStepResult:
      if (on_step_result) on_step_result(m.step_result());
      return false;
    case wire::Envelope::kEpisodeEnd:
      if (on_episode_end) on_episode_end(m.episode_end());
      return false;
    case wire::Envelope::kPolicyUpdate:
      if (on_policy_update) on_policy_update(m.policy_update());
      return false;
    case wire::Envelope::kPolicyReport:
      if (on_policy_report) on_policy_report(m.policy_report());
      return false;
    case wire::Envelope::kClaimed:
      drones_.assign(m.claimed().drones().begin(), m.claimed().drones().end());
      return false;
    case wire::Envelope::kError:
      if (m.error().fatal()) {
        end_reason_ = m.error().message();
        throw ClientError(ErrorKind::kServer,
                          wire::ErrorCode_Name(m.error().code()) + ": " + m.error().message(),
                          m.error().code());
      }
      errors_.push_back(m.error());
      if (on_error) on_error(m.error());
      return false;
    case wire::Envelope::kRoomClosed:
      end_reason_ = "room " + m.room_closed().room() + " closed: " + m.room_closed().reason();
      drones_.clear();
      return true;
    case wire::Envelope::kGoodbye:
      end_reason_ = "server said goodbye: " + m.goodbye().reason();
      return true;
    default:
      return false;  // replies nobody waits for (RoomList, ...)
  }
}

std::optional<DroneObservation> Client::NextObservation() {
  // With a stall timeout: the time by which the next message must have arrived.
  const auto stall = options_.stall_timeout;
  auto deadline = std::chrono::steady_clock::now() + stall;
  while (!ended_) {
    if (!ready_.empty()) {
      DroneObservation obs = std::move(ready_.front());
      ready_.pop_front();
      return obs;
    }
    wire::Envelope env;
    if (!backlog_.empty()) {
      env = std::move(backlog_.front());
      backlog_.pop_front();
    } else {
      if (options_.should_stop && options_.should_stop()) {
        end_reason_ = "stopped";
        ended_ = true;
        break;
      }
      std::chrono::milliseconds wait(options_.should_stop ? 100 : 3600000);
      if (stall.count() > 0) {
        const auto left = std::chrono::ceil<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
          throw ClientError(ErrorKind::kTimeout, "no message from the server " + peer_ +
                                                     " within " + std::to_string(stall.count()) +
                                                     " ms");
        }
        wait = std::min(wait, left);
      }
      auto got = Receive(wait);
      if (!got) continue;
      deadline = std::chrono::steady_clock::now() + stall;
      env = std::move(*got);
    }
    if (env.has_observation()) {
      const auto& o = env.observation();
      DroneObservation obs;
      obs.room = o.room();
      obs.episode = o.episode();
      obs.step = o.step();
      obs.drone = o.drone();
      std::vector<DroneState> states = wire::FromWire(o.drones());
      // A drone nobody controls waits where it is: presented as one whose goal is the node it
      // holds, so that the search module (and any policy) plans around it as an obstacle.
      for (const auto& v : o.drones()) {
        if (!v.uncontrolled() || v.drone() < 0 || v.drone() >= static_cast<int>(states.size()))
          continue;
        DroneState& d = states[v.drone()];
        if (d.Active() && !d.pos.OnEdge()) d.goal = d.pos.node;
        obs.uncontrolled.push_back(v.drone());
      }
      obs.drones = SwarmStates(std::move(states));
      obs.action_mask.assign(o.action_mask().begin(), o.action_mask().end());
      for (NodeId v = 0; v < static_cast<NodeId>(obs.action_mask.size()); ++v) {
        if (obs.action_mask[v]) obs.legal.push_back(v);
      }
      if (obs.drone < 0 || obs.drone >= static_cast<DroneId>(obs.drones.size())) {
        throw ClientError(ErrorKind::kProtocol, "observation for drone " +
                                                    std::to_string(obs.drone) + " among " +
                                                    std::to_string(obs.drones.size()) + " drones");
      }
      DrainDecoder();  // so that Act knows whether more of this step's observations wait
      return obs;
    }
    if (env.has_swarm_observation()) {
      OnSwarm(env.swarm_observation());
      continue;
    }
    if (env.has_step_result() && env.step_result().swarm()) {
      if (held_result_) DeliverHeldResult(nullptr);
      if (on_step_result) held_result_ = std::move(*env.mutable_step_result());
      continue;
    }
    if (held_result_) DeliverHeldResult(nullptr);  // its SwarmObservation never came
    if (Dispatch(env)) ended_ = true;
  }
  return std::nullopt;
}

void Client::DeliverHeldResult(const wire::SwarmObservation* frame) {
  wire::StepResult r = std::move(*held_result_);
  held_result_.reset();
  if (frame != nullptr && options_.step_result_drones && frame->episode() == r.episode() &&
      frame->step() == r.step()) {
    if (frame->full()) {  // every view as sent (DRP fields too), less the Observation-only flag
      *r.mutable_drones() = frame->drones();
      for (auto& v : *r.mutable_drones()) v.clear_uncontrolled();
      *r.mutable_drp_obs() = frame->drp_obs();
    } else {
      const auto& drones = swarm_.drones();
      for (DroneId i = 0; i < static_cast<DroneId>(drones.size()); ++i) {
        wire::DroneView* v = r.add_drones();
        *v = wire::ToWire(drones[i], i);
        if (swarm_.orders()[i] != 0) v->set_order(swarm_.orders()[i]);
      }
    }
  }
  if (on_step_result) on_step_result(r);
}

void Client::OnSwarm(const wire::SwarmObservation& frame) {
  wire::SwarmState::Result result;
  try {
    result = swarm_.Apply(frame);
  } catch (const std::invalid_argument& e) {
    throw ClientError(ErrorKind::kProtocol, std::string("bad SwarmObservation: ") + e.what());
  }
  if (result == wire::SwarmState::Result::kGap) {
    ++swarm_gaps_;
    if (held_result_) DeliverHeldResult(nullptr);
    if (!resync_sent_) {  // one request per gap; the full frame answers it
      wire::Envelope env;
      env.mutable_swarm_resync();
      Send(env);
      resync_sent_ = true;
    }
    return;
  }
  ++swarm_frames_;
  resync_sent_ = false;
  if (held_result_) DeliverHeldResult(&frame);
  if (frame.acting().empty()) return;
  // A drone nobody controls waits where it is: presented as one whose goal is the node it
  // holds (as for an Observation), so that policies plan around it as an obstacle.
  std::vector<DroneState> states = swarm_.drones();
  std::vector<DroneId> uncontrolled;
  for (DroneId i = 0; i < static_cast<DroneId>(states.size()); ++i) {
    if (!swarm_.uncontrolled()[i]) continue;
    DroneState& d = states[i];
    if (d.Active() && !d.pos.OnEdge()) d.goal = d.pos.node;
    uncontrolled.push_back(i);
  }
  const SwarmStates shared(std::make_shared<const std::vector<DroneState>>(std::move(states)));
  for (const auto& a : frame.acting()) {
    if (a.drone() < 0 || a.drone() >= static_cast<DroneId>(shared.size())) {
      throw ClientError(ErrorKind::kProtocol, "swarm observation for drone " +
                                                  std::to_string(a.drone()) + " among " +
                                                  std::to_string(shared.size()) + " drones");
    }
    DroneObservation obs;
    obs.room = frame.room();
    obs.episode = frame.episode();
    obs.step = frame.step();
    obs.drone = a.drone();
    obs.drones = shared;
    obs.uncontrolled = uncontrolled;
    obs.legal.assign(a.legal().begin(), a.legal().end());
    obs.action_mask.assign(num_nodes_, false);
    for (NodeId v : obs.legal) {
      if (v < 0) continue;
      if (v >= static_cast<NodeId>(obs.action_mask.size())) obs.action_mask.resize(v + 1, false);
      obs.action_mask[v] = true;
    }
    ready_.push_back(std::move(obs));
  }
}

void Client::DrainDecoder() {
  std::string payload;
  while (decoder_.Next(payload) == FrameDecoder::Status::kFrame) {
    wire::Envelope env;
    if (!env.ParseFromString(payload)) {
      throw ClientError(ErrorKind::kProtocol, "the server sent an invalid Envelope of " +
                                                  std::to_string(payload.size()) + " bytes");
    }
    backlog_.push_back(std::move(env));
  }
  // An oversized frame stays in the decoder; Receive reports it.
}

bool Client::ObservationPending() const {
  if (!ready_.empty()) return true;
  return std::any_of(backlog_.begin(), backlog_.end(),
                     [](const wire::Envelope& e) { return e.has_observation(); });
}

void Client::Act(const DroneObservation& obs, NodeId target) {
  wire::Envelope env;
  auto* a = env.mutable_action();
  a->set_episode(obs.episode);
  a->set_step(obs.step);
  a->set_drone(obs.drone);
  a->set_target(target);
  std::string payload;
  env.SerializeToString(&payload);
  AppendFrame(outbox_, payload);
  if (!ObservationPending()) Flush();
}

void Client::SendPolicyUpdate(const std::string& format, uint64_t version, std::string data) {
  wire::Envelope env;
  auto* u = env.mutable_policy_update();
  u->set_format(format);
  u->set_version(version);
  u->set_data(std::move(data));
  Send(env);
}

void Client::ReportPolicy(const std::string& format, uint64_t version, bool accepted,
                          const std::string& detail) {
  wire::Envelope env;
  auto* r = env.mutable_policy_report();
  r->set_format(PrintableText(format, 128));
  r->set_version(version);
  r->set_accepted(accepted);
  r->set_detail(PrintableText(detail));  // may quote the rejected bytes: never raw
  Send(env);
}

void Client::Goodbye(const std::string& reason) {
  if (!connected()) return;
  wire::Envelope env;
  env.mutable_goodbye()->set_reason(reason);
  try {
    Send(env);
  } catch (const ClientError&) {
  }
  Close();
}

void Client::Close() {
  if (!socket_) return;
  if (!outbox_.empty() && connected()) {
    try {
      Flush();
    } catch (const ClientError&) {
    }
  }
  outbox_.clear();
  boost::system::error_code ignored;
  socket_->socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket_->socket.close(ignored);
}

}  // namespace skylane::client
