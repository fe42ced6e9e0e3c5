#include "server/session.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <string>
#include <string_view>

#include "server/dispatcher.h"

namespace skylane::server {

namespace asio = boost::asio;

Session::Session(asio::ip::tcp::socket socket, Dispatcher& dispatcher, uint64_t id, Limits limits,
                 Strand owner)
    : owner_(std::move(owner)),
      socket_(std::move(socket)),
      socket_context_(&asio::query(socket_.get_executor(), asio::execution::context)),
      handshake_timer_(socket_.get_executor()),
      dispatcher_(dispatcher),
      id_(id),
      limits_(limits),
      decoder_(limits.max_frame_size) {
  boost::system::error_code ec;
  const auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
  socket_.set_option(asio::ip::tcp::no_delay(true), ec);
}

Session::~Session() {
  if (limits_.buffered_total != nullptr) *limits_.buffered_total -= accounted_buffered_;
}

Strand Session::owner() const {
  std::lock_guard<std::mutex> lock(owner_mutex_);
  return owner_;
}

void Session::HandOver(const Strand& to, std::function<void()> then) {
  if (in_frames_) {  // HandleFrames commits it once the frame's handling returned
    handover_to_ = to;
    handover_then_ = std::move(then);
    paused_ = true;
    return;
  }
  CommitHandOver(to, std::move(then), /*resume=*/false);
}

// The last thing the old owner does with the session: from here on, its handlers run on `to`.
void Session::CommitHandOver(const Strand& to, std::function<void()> then, bool resume) {
  {
    std::lock_guard<std::mutex> lock(owner_mutex_);
    owner_ = to;
  }
  // Posted, never run inline: the old strand is left first.
  PostToOwner([self = shared_from_this(), to, then = std::move(then), resume] {
    if (then) then();
    if (!resume) return;
    if (self->owner() == to) {
      self->HandleFrames(Clock::now(), /*popped=*/true);
    } else {  // `then` handed it on again: the frames follow it
      self->PostToOwner([self] { self->HandleFrames(Clock::now(), /*popped=*/true); });
    }
  });
}

uint64_t Session::queue_limit() const {
  return role_ == wire::ROLE_DRONE || !handshaken_ ? limits_.drone_max_queued_bytes
                                                   : limits_.max_queued_bytes;
}

void Session::AccountBuffered() {
  const uint64_t now = closed_ ? 0 : decoder_.buffered();
  if (limits_.buffered_total != nullptr) {
    if (now >= accounted_buffered_) {
      *limits_.buffered_total += now - accounted_buffered_;
    } else {
      *limits_.buffered_total -= accounted_buffered_ - now;
    }
  }
  accounted_buffered_ = now;
}

bool Session::CheckFrameDeadline(Clock::time_point now) {
  if (closing() || limits_.frame_timeout_ms == 0 || frame_started_ == Clock::time_point::max()) {
    return false;
  }
  const uint64_t length = decoder_.pending_length();
  const uint64_t allowed_ms = limits_.frame_timeout_ms +
                              length * 1000 / std::max<uint32_t>(1, limits_.min_frame_bytes_per_s);
  if (now - frame_started_ <= std::chrono::milliseconds(allowed_ms)) return false;
  dispatcher_.OnFramingError(
      *this, wire::FRAME_TIMEOUT,
      "a frame of " + std::to_string(length) + " bytes (" + std::to_string(decoder_.buffered()) +
          " received) did not arrive within " + std::to_string(allowed_ms) + " ms");
  return true;
}

std::string Session::label() const {
  // Appended piece by piece: GCC 12's -Wrestrict misfires on the "#" + ... chain once the
  // unity build inlines it.
  std::string s = "#";
  s += std::to_string(id_);
  s += ' ';
  s += name_.empty() ? std::string_view("?") : std::string_view(name_);
  s += '@';
  s += peer_;
  return s;
}

void Session::SetHandshake(std::string name, wire::Role role, uint32_t protocol_minor) {
  name_ = std::move(name);
  role_ = role;
  protocol_minor_ = protocol_minor;
  handshaken_ = true;
  if (!closing()) handshake_timer_.cancel();
}

void Session::Start() {
  if (limits_.handshake_timeout_ms > 0) {
    handshake_timer_.expires_after(std::chrono::milliseconds(limits_.handshake_timeout_ms));
    handshake_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
      self->Complete([self, ec] {
        if (ec || self->handshaken_ || self->closing()) return;
        self->dispatcher_.OnHandshakeTimeout(*self);
      });
    });
  }
  DoRead();
}

void Session::DoRead() {
  if (closed_ || reading_) return;
  reading_ = true;
  socket_.async_read_some(
      asio::buffer(read_buffer_),
      [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
        self->Complete([self, ec, n] { self->OnRead(ec, n); });
      });
}

void Session::OnRead(const boost::system::error_code& ec, std::size_t n) {
  reading_ = false;
  if (closed_) return;
  if (closing_) {  // draining after a close: discard input until the peer closes too
    if (ec) {
      CloseSocket();
    } else {
      DoRead();
    }
    return;
  }
  if (ec) {
    if (ec == asio::error::operation_aborted) return;
    if (ec == asio::error::eof) {
      if (decoder_.buffered() > 0 && !decoder_.failed()) {
        dispatcher_.OnFramingError(*this, wire::MALFORMED_FRAME,
                                   "stream ended inside a frame (" +
                                       std::to_string(decoder_.buffered()) +
                                       " bytes of an incomplete frame)");
        return;
      }
      Close("closed by peer");
    } else {
      Abort("read error: " + ec.message());
    }
    return;
  }
  const auto now = Clock::now();
  last_input_ = now;
  if (limits_.counters != nullptr) limits_.counters->bytes_received += n;
  decoder_.Feed(read_buffer_.data(), n);
  if (limits_.buffered_total != nullptr && limits_.max_buffered_bytes > 0 &&
      decoder_.buffered() > accounted_buffered_ &&
      *limits_.buffered_total + (decoder_.buffered() - accounted_buffered_) >
          limits_.max_buffered_bytes) {
    dispatcher_.OnFramingError(*this, wire::FRAME_TOO_LARGE,
                               "the server's budget for partly received frames (" +
                                   std::to_string(limits_.max_buffered_bytes) +
                                   " bytes, all connections) is exhausted");
    return;
  }
  HandleFrames(now, /*popped=*/false);
}

void Session::MoveSocketToOwner() {
  asio::io_context& target = owner().get_inner_executor().context();
  if (socket_context_ == &target || writing_ || reading_ || closing()) return;
  boost::system::error_code ec;
  const auto protocol = socket_.local_endpoint(ec).protocol();
  if (ec) return;
  const auto fd = socket_.release(ec);
  if (ec) return;  // the socket stays where it is (correct, a thread hop per event)
  asio::ip::tcp::socket moved(target);
  moved.assign(protocol, fd, ec);
  if (ec) {
    ::close(fd);
    Abort("cannot move the connection to its room's thread: " + ec.message());
    return;
  }
  socket_ = std::move(moved);
  // A handshaken session that is not closing waits on no timer: a fresh one on `target`.
  handshake_timer_ = asio::steady_timer(target);
  socket_context_ = &target;
}

void Session::HandleFrames(Clock::time_point now, bool popped) {
  MoveSocketToOwner();              // no read is in flight here
  std::string& payload = payload_;  // reused: no allocation per read once it has grown
  while (!closing()) {
    const auto status = decoder_.Next(payload);
    if (status == FrameDecoder::Status::kNeedMore) break;
    if (status == FrameDecoder::Status::kOversized) {
      dispatcher_.OnFramingError(*this, wire::FRAME_TOO_LARGE,
                                 "frame length " + std::to_string(decoder_.bad_length()) +
                                     " exceeds the limit of " +
                                     std::to_string(decoder_.max_frame_size()) + " bytes");
      return;
    }
    popped = true;
    if (limits_.counters != nullptr) ++limits_.counters->frames_received;
    in_frames_ = true;
    dispatcher_.OnFrame(*this, payload);
    in_frames_ = false;
    if (paused_) {  // handed over: the new owner handles the rest, then reads on
      paused_ = false;
      auto then = std::move(handover_then_);
      handover_then_ = nullptr;
      const Strand to = *handover_to_;
      handover_to_.reset();
      CommitHandOver(to, std::move(then), /*resume=*/true);
      return;  // the session is not ours any more
    }
  }
  if (decoder_.buffered() == 0) {
    frame_started_ = Clock::time_point::max();
  } else if (popped || frame_started_ == Clock::time_point::max()) {
    frame_started_ = now;
  }
  AccountBuffered();
  DoRead();  // also drains after a Close() issued while handling these frames
}

void Session::Send(const wire::Envelope& message) {
  if (closing()) return;
  wire::Frame frame;
  try {
    frame = wire::MakeFrame(message);
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", label(), e.what());
    return;
  }
  SendFrame(frame);
}

void Session::SendFrame(const wire::Frame& frame) {
  if (closing()) return;
  queued_bytes_ += frame->size();
  write_queue_.push_back(frame);
  if (queued_bytes_ > queue_limit()) {
    spdlog::warn("{}: outgoing queue of {} bytes exceeds the limit of {}; disconnecting", label(),
                 queued_bytes_, queue_limit());
    // Deferred: Send may run inside a room's broadcast loop.
    closing_ = true;
    PostToOwner([self = shared_from_this()] { self->DropSlowConsumer(); });
    return;
  }
  if (writing_ || flush_posted_) return;  // OnWrite or the posted flush takes it
  flush_posted_ = true;
  // Deferred on the io_context (a continuation: this thread runs it once the current handler
  // returns, without waking another thread), then on the owner strand.
  asio::defer(socket_.get_executor(), [self = shared_from_this()] {
    self->Complete([self] {
      self->flush_posted_ = false;
      self->DoWrite();
    });
  });
}

// The queue is dropped; the client is told SLOW_CONSUMER when its socket still takes the bytes
// at once (one non-blocking write), then the connection closes.
void Session::DropSlowConsumer() {
  if (closed_) return;
  if (limits_.counters != nullptr) {
    ++limits_.counters->slow_consumer_drops;
    limits_.counters->CountError(wire::SLOW_CONSUMER);
  }
  write_queue_.clear();
  queued_bytes_ = 0;
  if (!writing_) {
    wire::Envelope env;
    auto* e = env.mutable_error();
    e->set_code(wire::SLOW_CONSUMER);
    e->set_message("you do not read your socket: more than " + std::to_string(queue_limit()) +
                   " bytes were queued for you; closing");
    e->set_fatal(true);
    const auto frame = wire::MakeFrame(env);
    boost::system::error_code ec;
    socket_.non_blocking(true, ec);
    if (!ec) socket_.write_some(asio::buffer(*frame), ec);
  }
  Abort("slow consumer");
}

void Session::SendError(wire::ErrorCode code, const std::string& message, bool fatal) {
  // Every error sent on the wire is also a log line; a client repeating the same error is logged
  // for the first 3 times, then every 1000th time.
  const uint64_t count = ++error_counts_[code];
  if (limits_.counters != nullptr && !closing()) limits_.counters->CountError(code);
  if (fatal || count <= 3 || count % 1000 == 0) {
    spdlog::warn("{}: {} {}{}{}", label(), wire::ErrorCode_Name(code), message,
                 fatal ? " (closing)" : "",
                 count > 3 ? " (" + std::to_string(count) + " times so far)" : "");
  }
  wire::Envelope env;
  auto* e = env.mutable_error();
  e->set_code(code);
  e->set_message(message);
  e->set_fatal(fatal);
  Send(env);
  if (fatal) Close(std::string("fatal error ") + wire::ErrorCode_Name(code) + ": " + message);
}

void Session::DoWrite() {
  if (writing_ || closed_) return;
  if (write_queue_.empty()) {
    if (closing_) Linger();
    return;
  }
  writing_ = true;
  // Everything queued goes out in one gathered write (one syscall for a step's messages).
  in_flight_.clear();
  while (!write_queue_.empty() && in_flight_.size() < 64) {
    in_flight_.push_back(std::move(write_queue_.front()));
    write_queue_.pop_front();
  }
  buffers_.clear();
  for (const auto& f : in_flight_) buffers_.push_back(asio::buffer(*f));
  asio::async_write(
      socket_, buffers_,
      [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
        self->Complete([self, ec, n] { self->OnWrite(ec, n); });
      });
}

void Session::OnWrite(const boost::system::error_code& ec, std::size_t n) {
  writing_ = false;
  if (closed_) return;
  if (ec) {
    Abort("write error: " + ec.message());
    return;
  }
  for (const auto& f : in_flight_) queued_bytes_ -= f->size();
  if (limits_.counters != nullptr) {
    limits_.counters->frames_sent += in_flight_.size();
    limits_.counters->bytes_sent += n;
  }
  in_flight_.clear();
  DoWrite();
}

void Session::Close(const std::string& reason) {
  if (closing()) return;
  closing_ = true;
  close_reason_ = reason;
  // Whatever happens, the socket is gone within two seconds (a client that never reads).
  handshake_timer_.expires_after(std::chrono::seconds(2));
  handshake_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (!ec) self->Complete([self] { self->CloseSocket(); });
  });
  Notify(reason);
  if (!writing_ && write_queue_.empty()) Linger();
  // Otherwise OnWrite -> DoWrite lingers once the queue is flushed.
}

void Session::Abort(const std::string& reason) {
  closing_ = true;
  write_queue_.clear();
  queued_bytes_ = 0;
  Notify(reason);
  CloseSocket();
}

void Session::Notify(const std::string& reason) {
  if (notified_) return;
  notified_ = true;
  dispatcher_.OnClosed(*this, reason);
}

// Half-close and drain what the peer still sends, so that our last frames (an error, a goodbye)
// are not destroyed by a TCP reset caused by unread input.
void Session::Linger() {
  if (closed_ || lingering_) return;
  lingering_ = true;
  boost::system::error_code ignored;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
  if (!reading_) DoRead();
}

void Session::CloseSocket() {
  if (closed_) return;
  closed_ = true;
  frame_started_ = Clock::time_point::max();
  AccountBuffered();
  closing_ = true;
  boost::system::error_code ignored;
  handshake_timer_.cancel();
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
}

}  // namespace skylane::server
