// A blocking skylane client: connect, handshake, join a room, claim drones, act each step.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/core/graph.h"
#include "common/core/world.h"
#include "common/policy/policy.h"
#include "proto/frame_codec.h"
#include "proto/swarm.h"
#include "proto/wire.h"
#include "skylane.pb.h"

namespace skylane::client {

enum class ErrorKind {
  kConnection,  // cannot connect, or the socket failed
  kServer,      // the server answered with an Error message (code() says which)
  kProtocol,    // the server sent something this client cannot understand
  kTimeout,     // no reply in time
  kClosed,      // the connection closed (or the server said goodbye) before a reply
};
const char* ToString(ErrorKind kind);

class ClientError : public std::runtime_error {
 public:
  ClientError(ErrorKind kind, std::string message, wire::ErrorCode code = wire::ERROR_NONE);
  ErrorKind kind() const { return kind_; }
  wire::ErrorCode code() const { return code_; }

 private:
  ErrorKind kind_;
  wire::ErrorCode code_;
};

struct ClientOptions {
  std::string name = "skylane-client";
  wire::Role role = wire::ROLE_DRONE;
  uint32_t max_frame_size = 64u << 20;  // what this client accepts from the server
  std::chrono::milliseconds reply_timeout{10000};
  // The longest this client waits on a silent server (0 = for ever): NextObservation throws
  // ClientError(kTimeout) naming the server when no complete message arrives for this long, and
  // a send the server takes no byte of for this long throws the same (a stopped server's full
  // socket buffer). A learner's or drone's step deadline.
  std::chrono::milliseconds stall_timeout{0};
  // Polled (every 100 ms) while NextObservation waits; true ends the loop ("stopped").
  std::function<bool()> should_stop;
  // Before sleeping on the socket, keep trying to read for this long (busy polling): the answer
  // of a lockstep step then finds this thread awake (lower latency, one busy core). 0 = never.
  std::chrono::microseconds busy_poll{0};
  // The protocol minor announced in Hello (tests announce an older one: old clients are served).
  uint32_t protocol_minor = wire::kProtocolMinor;
  // How Claim asks for observations when both sides speak minor >= 4 (ClaimDrones.observations):
  // one SwarmObservation per step (deltas by default) instead of an Observation per drone.
  // NextObservation returns the same DroneObservations either way.
  wire::ObservationMode observations = wire::OBSERVE_SWARM_DELTAS;
  // In a swarm mode the server's StepResult leaves the drones out; on_step_result then gets it
  // with `drones` (and DRP's drp_obs) rebuilt from the swarm state once the step's
  // SwarmObservation arrived. false: handed over without them (saves decoding every drone).
  bool step_result_drones = true;
};

// The swarm's states of one step, shared (not copied) by the observations of a client's drones.
class SwarmStates {
 public:
  SwarmStates() : states_(std::make_shared<const std::vector<DroneState>>()) {}
  SwarmStates(std::vector<DroneState> states)  // NOLINT: implicit, as the vector it replaces
      : states_(std::make_shared<const std::vector<DroneState>>(std::move(states))) {}
  explicit SwarmStates(std::shared_ptr<const std::vector<DroneState>> states)
      : states_(std::move(states)) {}
  const DroneState& operator[](std::size_t i) const { return (*states_)[i]; }
  std::size_t size() const { return states_->size(); }
  bool empty() const { return states_->empty(); }
  auto begin() const { return states_->begin(); }
  auto end() const { return states_->end(); }
  const std::vector<DroneState>& vector() const { return *states_; }
  operator const std::vector<DroneState>&() const { return *states_; }  // NOLINT
  std::span<const DroneState> span() const { return *states_; }

 private:
  std::shared_ptr<const std::vector<DroneState>> states_;
};

struct RoomHandle {
  wire::RoomInfo info;
  wire::MapInfo map;
  std::shared_ptr<const Graph> graph;  // rebuilt from the map message
  const std::string& name() const { return info.config().name(); }
};

// One drone's observation as received; view() is the core Observation the policies take.
struct DroneObservation {
  std::string room;
  uint64_t episode = 0;
  int step = 0;
  DroneId drone = kNoDrone;
  SwarmStates drones;
  std::vector<bool> action_mask;  // |V| flags
  std::vector<NodeId> legal;      // the same as ascending node ids
  // Drones no client controls (they wait); each one AT a node has its goal set to that node in
  // `drones`, so policies see it as an obstacle that stays.
  std::vector<DroneId> uncontrolled;
  Observation view() const { return Observation{drone, step, drones.span()}; }
};

class Client {
 public:
  explicit Client(ClientOptions options = {});
  explicit Client(const std::string& name, wire::Role role = wire::ROLE_DRONE);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;

  // Connects and performs the handshake; throws ClientError.
  const wire::Welcome& Connect(const std::string& host, uint16_t port);
  // Connects without a handshake (for speaking the protocol by hand: Send/SendRaw/Receive).
  void ConnectRaw(const std::string& host, uint16_t port);
  // Half-closes the sending side (the server sees end of stream; replies can still be read).
  void ShutdownSend();
  RoomHandle Join(const std::string& room);
  RoomHandle Create(const wire::RoomConfig& config);
  std::vector<DroneId> Claim(int count);                           // any free drones
  std::vector<DroneId> ClaimIds(const std::vector<DroneId>& ids);  // these drones
  std::vector<wire::RoomInfo> ListRooms();

  // The agent loop: the next observation of one of this client's drones. Other messages go to
  // the handlers below. nullopt when the room closed or the server said goodbye. A fatal server
  // error throws ClientError(kServer); a server silent for options' stall_timeout (if set),
  // ClientError(kTimeout).
  std::optional<DroneObservation> NextObservation();
  // Sends the drone's action. When more observations of this client's drones are already
  // received (one client flying several drones), the action is held and leaves together with
  // the others in one write: at the next Act without pending observations, the next wait for
  // input (NextObservation, Receive), any Send, Flush or Close.
  void Act(const DroneObservation& obs, NodeId target);
  void Flush();  // sends held actions now

  void SendPolicyUpdate(const std::string& format, uint64_t version, std::string data);
  void ReportPolicy(const std::string& format, uint64_t version, bool accepted,
                    const std::string& detail = "");
  void Goodbye(const std::string& reason = "done");  // polite close
  void Close();

  // Low level: send one message / raw bytes; receive one message (nullopt on timeout).
  void Send(const wire::Envelope& message);
  void SendRaw(std::string_view bytes);
  std::optional<wire::Envelope> Receive(std::chrono::milliseconds timeout);

  std::function<void(const wire::EpisodeStart&)> on_episode_start;
  std::function<void(const wire::StepResult&)> on_step_result;
  std::function<void(const wire::EpisodeEnd&)> on_episode_end;
  std::function<void(const wire::PolicyUpdate&)> on_policy_update;
  std::function<void(const wire::PolicyReport&)> on_policy_report;
  std::function<void(const wire::Error&)> on_error;  // non-fatal errors (warnings)

  const wire::Welcome& welcome() const { return welcome_; }
  const std::vector<DroneId>& drones() const { return drones_; }
  bool connected() const;
  const std::string& end_reason() const { return end_reason_; }  // why the loop ended
  const std::string& peer() const { return peer_; }              // "HOST:PORT" of the last connect
  void set_stall_timeout(std::chrono::milliseconds timeout) { options_.stall_timeout = timeout; }
  const std::vector<wire::Error>& errors() const { return errors_; }  // non-fatal, in order
  // Swarm observations (minor 4): frames applied, gaps found (each answered by a SwarmResync).
  uint64_t swarm_frames() const { return swarm_frames_; }
  uint64_t swarm_gaps() const { return swarm_gaps_; }
  const wire::SwarmState& swarm() const { return swarm_; }

 private:
  wire::Envelope AwaitReply(wire::Envelope::BodyCase expected);
  // Handles an asynchronous message; returns true when the loop must end.
  bool Dispatch(const wire::Envelope& message);
  RoomHandle MakeRoom(const wire::RoomJoined& joined);
  // Moves every complete frame the decoder holds into backlog_ (parsed).
  void DrainDecoder();
  bool ObservationPending() const;
  // A SwarmObservation: applied (or a gap answered by SwarmResync); its drones join ready_.
  void OnSwarm(const wire::SwarmObservation& frame);
  // The StepResult held for the step's SwarmObservation, handed to on_step_result.
  void DeliverHeldResult(const wire::SwarmObservation* frame);
  void SetClaimMode(wire::ClaimDrones* claim) const;
  void WriteAll(std::string_view first, std::string_view second);

  struct Socket;
  ClientOptions options_;
  std::unique_ptr<Socket> socket_;
  FrameDecoder decoder_;
  wire::Welcome welcome_;
  std::vector<DroneId> drones_;
  std::deque<wire::Envelope> backlog_;  // messages received while awaiting a reply
  std::string outbox_;                  // framed actions held by Act
  std::deque<DroneObservation> ready_;  // a SwarmObservation's drones not yet returned
  wire::SwarmState swarm_;
  std::optional<wire::StepResult> held_result_;
  bool resync_sent_ = false;
  int num_nodes_ = 0;  // of the room's map: the length of action_mask
  uint64_t swarm_frames_ = 0;
  uint64_t swarm_gaps_ = 0;
  std::vector<wire::Error> errors_;
  std::string end_reason_;
  std::string peer_;
  bool ended_ = false;
};

}  // namespace skylane::client
