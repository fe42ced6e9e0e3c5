// One client connection: reads frames, hands each to the dispatcher, owns one write queue. It is
// owned by one strand at a time (the lobby's, or its room's once it joined): every handler of its
// socket and timer runs there (OnOwner hops to the current owner), so its state and its writes
// are only ever touched by the strand that owns it. HandOver moves it between strands.
#pragma once

#include <array>
#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "proto/frame_codec.h"
#include "proto/messages.h"
#include "server/participant.h"
#include "server/strand.h"
#include "server/wire_counters.h"
#include "skylane.pb.h"

namespace skylane::server {

class Dispatcher;
class Room;

class Session : public Participant, public std::enable_shared_from_this<Session> {
 public:
  struct Limits {
    uint32_t max_frame_size = kDefaultMaxFrameSize;
    uint32_t handshake_timeout_ms = 10000;
    uint64_t max_queued_bytes = 64u << 20;        // observers and learners
    uint64_t drone_max_queued_bytes = 64u << 20;  // drones (and before Hello)
    uint32_t frame_timeout_ms = 0;                // 0 = no per-frame deadline
    uint32_t min_frame_bytes_per_s = 1u << 20;
    // Partial input frames of all sessions together (shared counter; nullptr = no budget).
    std::atomic<uint64_t>* buffered_total = nullptr;
    uint64_t max_buffered_bytes = 0;
    // Frames, bytes and errors of every session together, for /metrics (nullptr = not counted).
    WireCounters* counters = nullptr;
  };
  using Clock = std::chrono::steady_clock;

  // `owner`: the strand it starts on (the lobby's).
  Session(boost::asio::ip::tcp::socket socket, Dispatcher& dispatcher, uint64_t id, Limits limits,
          Strand owner);

  void Start();  // on the owner

  // Any thread: the strand that owns the session now.
  Strand owner() const;
  // Any thread: runs `f` on the owner strand, after the calling handler (posted); when the owner
  // changed by then, it follows the session to its new owner.
  template <class F>
  void PostToOwner(F f) {
    const Strand to = owner();
    boost::asio::post(to, [self = shared_from_this(), to, f = std::move(f)]() mutable {
      self->RunOnOwner(to, std::move(f));
    });
  }
  // On the owner: the session moves to `to` (its room's strand, or the lobby's). Frames not yet
  // handled wait; on `to`, `then` runs first, then they are handled there. Nothing may touch the
  // session on the old strand after this call.
  void HandOver(const Strand& to, std::function<void()> then);

  // Queues one framed Envelope. Never blocks; a client whose queue exceeds max_queued_bytes is
  // disconnected (SLOW_CONSUMER). The write starts once the current handler returns, so that
  // everything one handler sends to this client (a step's result and its observations) leaves
  // in one gathered write.
  void Send(const wire::Envelope& message) override;
  // Queues a frame serialized once and shared with other recipients (a room's broadcast).
  void SendFrame(const wire::Frame& frame) override;
  void SendError(wire::ErrorCode code, const std::string& message, bool fatal = false) override;
  // Stops handling input, flushes what is queued, then closes (at most 2 s later). The
  // dispatcher's OnClosed runs at once. `reason` goes to the log.
  void Close(const std::string& reason);
  void Disconnect(const std::string& reason) override { Close(reason); }
  // Closes at once, dropping the queue.
  void Abort(const std::string& reason);
  ~Session() override;

  // When input last arrived (or the session started, or a request of its was answered late).
  Clock::time_point last_input() const { return last_input_; }
  void Touch() { last_input_ = Clock::now(); }
  // Closes with FRAME_TIMEOUT when a partial frame is overdue; returns true then.
  bool CheckFrameDeadline(Clock::time_point now);

  uint64_t id() const { return id_; }
  ParticipantId participant_id() const override { return id_; }
  const std::string& peer() const { return peer_; }
  const std::string& name() const override { return name_; }
  std::string label() const override;  // "#id name@peer" for logs
  wire::Role role() const override { return role_; }
  uint32_t protocol_minor() const override { return protocol_minor_; }
  bool handshaken() const { return handshaken_; }
  // Any thread (atomics).
  bool closed() const { return closed_; }
  bool closing() const { return closing_ || closed_; }
  Room* room() const { return room_; }
  int bad_frames() const { return bad_frames_; }

  void SetHandshake(std::string name, wire::Role role, uint32_t protocol_minor = 0);
  void SetRoom(Room* room) { room_ = room; }  // with the hand-over to its strand
  // A CreateRoom of this client waits for its map to load.
  bool creating_room() const { return creating_room_; }
  void SetCreatingRoom(bool creating) { creating_room_ = creating; }
  int CountBadFrame() { return ++bad_frames_; }

 private:
  // Runs `f` when `on` (the strand now running) still owns the session, else follows it.
  template <class F>
  void RunOnOwner(const Strand& on, F f) {
    if (owner() != on) {
      PostToOwner(std::move(f));
      return;
    }
    f();
  }
  // A completion handler of the socket or the timer: runs `f` on the owner (at once when the
  // owner is free, this being the io_context's thread).
  template <class F>
  void Complete(F f) {
    const Strand on = owner();
    boost::asio::dispatch(on, [self = shared_from_this(), on, f = std::move(f)]() mutable {
      self->RunOnOwner(on, std::move(f));
    });
  }
  void DoRead();
  void OnRead(const boost::system::error_code& ec, std::size_t n);
  // Handles the complete frames decoded so far, then reads on; stops early on a hand-over.
  void HandleFrames(Clock::time_point now, bool popped);
  // With no read or write in flight: re-registers the socket (and its timer) with the owner's
  // io_context (its thread), so that a room's traffic stays on the room's thread.
  void MoveSocketToOwner();
  void CommitHandOver(const Strand& to, std::function<void()> then, bool resume);
  void DoWrite();
  void OnWrite(const boost::system::error_code& ec, std::size_t n);
  void Linger();
  void CloseSocket();
  void Notify(const std::string& reason);
  void DropSlowConsumer();
  void AccountBuffered();
  uint64_t queue_limit() const;

  mutable std::mutex owner_mutex_;
  Strand owner_;            // guarded by owner_mutex_; changed only by the owner itself (HandOver)
  bool in_frames_ = false;  // HandleFrames is running
  bool paused_ = false;     // a hand-over waits for the frame's handling to return
  std::optional<Strand> handover_to_;  // where, and what runs there first
  std::function<void()> handover_then_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::execution_context* socket_context_;  // where socket_ and the timer are registered
  boost::asio::steady_timer handshake_timer_;
  Dispatcher& dispatcher_;
  uint64_t id_;
  Limits limits_;
  std::string peer_;
  std::string name_;
  wire::Role role_ = wire::ROLE_UNSPECIFIED;
  uint32_t protocol_minor_ = 0;
  bool handshaken_ = false;
  Room* room_ = nullptr;
  bool creating_room_ = false;
  int bad_frames_ = 0;
  std::map<int, uint64_t> error_counts_;  // per code, for rate-limited logging
  Clock::time_point last_input_ = Clock::now();
  Clock::time_point frame_started_ = Clock::time_point::max();
  uint64_t accounted_buffered_ = 0;  // our share of *limits_.buffered_total

  FrameDecoder decoder_;
  std::string payload_;  // the frame being handled (its capacity is kept between reads)
  std::array<char, 16384> read_buffer_{};
  std::deque<wire::Frame> write_queue_;
  std::vector<wire::Frame> in_flight_;  // frames of the write in progress
  std::vector<boost::asio::const_buffer> buffers_;
  uint64_t queued_bytes_ = 0;
  bool writing_ = false;
  bool flush_posted_ = false;  // a DoWrite is posted for what Send queued
  bool reading_ = false;
  bool lingering_ = false;
  bool notified_ = false;
  std::atomic<bool> closing_{false};  // no more frames handled or sent; closes once flushed
  std::atomic<bool> closed_{false};   // socket closed
  std::string close_reason_;
};

}  // namespace skylane::server
