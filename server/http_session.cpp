#include "server/http_session.h"

#include <spdlog/spdlog.h>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/http/file_body.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>
#include <chrono>
#include <deque>
#include <optional>
#include <string>
#include <utility>

#include "server/client_text.h"
#include "server/event_loop.h"

namespace skylane::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

// Runs one handler of `connection`: a failure (e.g. a client's bytes that a JSON or text step
// cannot take) closes that one connection, logged rate-limited, and never reaches the event loop.
template <class Body>
void Guarded(HttpConnection& connection, const char* where, Body&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    LogHandlerFailure(std::string("http ") + where, e.what());
    connection.Stop();
  }
}

// A WebSocket viewer: one write at a time from a queue of shared messages; reads only to answer
// pings and notice the close (its messages are ignored, bounded by read_message_max).
class ViewerSession : public HttpViewer, public std::enable_shared_from_this<ViewerSession> {
 public:
  ViewerSession(tcp::socket socket, HttpServer& http, std::weak_ptr<bool> alive)
      : ws_(std::move(socket)), http_(http), alive_(std::move(alive)) {}

  void Start(http::request<http::string_body> request) {
    const HttpConfig& c = http_.config();
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = std::chrono::seconds(10);
    timeout.idle_timeout = c.idle_timeout_ms > 0 ? std::chrono::milliseconds(c.idle_timeout_ms)
                                                 : websocket::stream_base::none();
    timeout.keep_alive_pings = true;  // a vanished viewer misses its pong and is closed
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(timeout);
    ws_.read_message_max(c.max_request_bytes);
    ws_.text(true);
    room_ = HttpQueryParam(std::string(request.target()), "room");
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (ec || self->alive_.expired()) return self->Stop();
      Guarded(*self, "viewer subscribe", [&] {
        self->accepted_ = true;
        if (auto error = self->http_.Subscribe(self->room_, self)) {
          self->Push(std::make_shared<const std::string>(*error));
          self->Finish();
          return;
        }
        spdlog::info("http: viewer of room {} connected", Printable(self->room_));
        self->Read();
      });
    });
  }

  bool Push(std::shared_ptr<const std::string> message) override {
    if (closed_ || finishing_) return !closed_;
    if (queued_bytes_ + message->size() > http_.config().viewer_max_queued_bytes) {
      spdlog::warn("http: viewer of room {} dropped: {} bytes unsent (limit {})", Printable(room_),
                   queued_bytes_ + message->size(), http_.config().viewer_max_queued_bytes);
      http_.CountDropped();
      Stop();
      return false;
    }
    queued_bytes_ += message->size();
    queue_.push_back(std::move(message));
    if (accepted_ && !writing_) Write();
    return true;
  }

  void Finish() override {
    finishing_ = true;
    if (!writing_ && queue_.empty() && accepted_) Close();
  }

  bool closed() const override { return closed_; }

  void Stop() override {
    if (closed_) return;
    closed_ = true;
    queue_.clear();
    queued_bytes_ = 0;
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

 private:
  void Read() {
    if (!queue_.empty() && !writing_) Write();
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->Stop();
      const std::string text = beast::buffers_to_string(self->in_.data());
      self->in_.consume(self->in_.size());
      if (self->alive_.expired()) return self->Stop();
      Guarded(*self, "viewer message", [&] {
        if (auto answer = self->http_.OnViewerMessage(self->room_, text)) {
          self->Push(std::make_shared<const std::string>(*answer));
        }
        self->Read();
      });
    });
  }

  void Write() {
    if (closed_) return;
    if (queue_.empty()) {
      if (finishing_) Close();
      return;
    }
    writing_ = true;
    // The message stays alive until the write completes, even when Stop clears the queue.
    auto message = queue_.front();
    ws_.async_write(asio::buffer(*message),
                    [self = shared_from_this(), message](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      if (ec || self->closed_) return self->Stop();
                      Guarded(*self, "viewer write", [&] {
                        self->queued_bytes_ -= self->queue_.front()->size();
                        self->queue_.pop_front();
                        self->Write();
                      });
                    });
  }

  void Close() {
    if (closed_ || closing_) return;
    closing_ = true;
    ws_.async_close(websocket::close_code::normal,
                    [self = shared_from_this()](beast::error_code) { self->Stop(); });
  }

  websocket::stream<beast::tcp_stream> ws_;
  HttpServer& http_;
  std::weak_ptr<bool> alive_;
  std::string room_;
  beast::flat_buffer in_;
  std::deque<std::shared_ptr<const std::string>> queue_;
  uint64_t queued_bytes_ = 0;
  bool accepted_ = false;
  bool writing_ = false;
  bool finishing_ = false;
  bool closing_ = false;
  bool closed_ = false;
};

// Plain HTTP: one request at a time, keep-alive, each read bounded in size and time.
class HttpSession : public HttpConnection, public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, HttpServer& http, std::weak_ptr<bool> alive)
      : stream_(std::move(socket)), http_(http), alive_(std::move(alive)) {}

  void Read() {
    parser_.emplace();
    parser_->header_limit(http_.config().max_request_bytes);
    parser_->body_limit(http_.config().max_request_bytes);
    if (http_.config().idle_timeout_ms > 0) {
      stream_.expires_after(std::chrono::milliseconds(http_.config().idle_timeout_ms));
    }
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                       if (self->alive_.expired() || self->stopped_) return;
                       if (ec == http::error::header_limit || ec == http::error::body_limit ||
                           ec == http::error::buffer_overflow) {
                         HttpReply r{413, "text/plain; charset=utf-8", "request too large\n"};
                         return self->Reply(r, false);
                       }
                       if (ec) return self->Stop();
                       Guarded(*self, "request", [&] { self->Handle(); });
                     });
  }

  void Stop() override {
    if (stopped_) return;
    stopped_ = true;
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
  }

 private:
  void Handle() {
    http::request<http::string_body> request = parser_->release();
    const std::string target(request.target());
    if (websocket::is_upgrade(request)) {
      if (HttpPath(target) != "/ws") {
        return Reply({404, "text/plain; charset=utf-8", "no WebSocket at this path\n"}, false);
      }
      stream_.expires_never();
      auto viewer = std::make_shared<ViewerSession>(stream_.release_socket(), http_, alive_);
      stopped_ = true;
      http_.Register(viewer);
      viewer->Start(std::move(request));
      return;
    }
    if (request.method() != http::verb::get && request.method() != http::verb::head) {
      return Reply({405, "text/plain; charset=utf-8", "only GET and HEAD\n"}, request.keep_alive(),
                   request.method() == http::verb::head);
    }
    Reply(http_.Get(target), request.keep_alive(), request.method() == http::verb::head);
  }

  template <class Body>
  static void SetHeaders(http::response<Body>& response, const HttpReply& reply, bool keep_alive) {
    response.set(http::field::server, "skylane-server");
    response.set(http::field::content_type, reply.content_type);
    response.set(http::field::cache_control, "no-store");
    response.set("X-Content-Type-Options", "nosniff");
    response.keep_alive(keep_alive);
  }

  void Reply(const HttpReply& reply, bool keep_alive, bool head_only = false) {
    if (!reply.file.empty()) return ReplyFile(reply, keep_alive, head_only);
    auto response = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(reply.status), 11);
    SetHeaders(*response, reply, keep_alive);
    if (head_only) {
      response->content_length(reply.body.size());
    } else {
      response->body() = reply.body;
      response->prepare_payload();
    }
    Send(std::move(response), keep_alive, nullptr);
  }

  // A file, read and sent a chunk at a time (Beast's file body: a few KiB in memory, whatever
  // the file's size), while one of the server's replay-stream slots is held.
  void ReplyFile(const HttpReply& reply, bool keep_alive, bool head_only) {
    auto slot = http_.AcquireReplayStream();
    if (!slot) {
      return Reply({503, "text/plain; charset=utf-8",
                    "too many replay downloads at once; try again shortly\n"},
                   keep_alive, head_only);
    }
    auto response = std::make_shared<http::response<http::file_body>>(
        static_cast<http::status>(reply.status), 11);
    beast::error_code ec;
    response->body().open(reply.file.c_str(), beast::file_mode::scan, ec);
    if (ec) {
      return Reply({404, "text/plain; charset=utf-8", "the replay cannot be read\n"}, keep_alive,
                   head_only);
    }
    SetHeaders(*response, reply, keep_alive);
    if (head_only) {
      response->content_length(response->body().size());
      response->body().close();
    } else {
      response->prepare_payload();
    }
    Send(std::move(response), keep_alive, std::move(slot));
  }

  template <class Response>
  void Send(std::shared_ptr<Response> response, bool keep_alive, std::shared_ptr<void> slot) {
    if (http_.config().idle_timeout_ms > 0) {
      stream_.expires_after(std::chrono::milliseconds(http_.config().idle_timeout_ms));
    }
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response, keep_alive, slot = std::move(slot)](
                          beast::error_code ec, std::size_t) mutable {
                        slot.reset();  // the slot is free once the response is out
                        if (ec || !keep_alive || self->alive_.expired()) return self->Stop();
                        Guarded(*self, "request", [&] { self->Read(); });
                      });
  }

  beast::tcp_stream stream_;
  HttpServer& http_;
  std::weak_ptr<bool> alive_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  bool stopped_ = false;
};

}  // namespace

void StartHttpSession(tcp::socket socket, HttpServer& http, std::weak_ptr<bool> alive) {
  if (http.num_connections() >= http.config().max_connections) {
    spdlog::warn("http: connection refused: {} connections is the limit",
                 http.config().max_connections);
    // Best effort and never blocking: a short 503 if the socket has room, then close.
    static const std::string kBusy =
        "HTTP/1.1 503 Service Unavailable\r\nContent-Length: 21\r\nConnection: close\r\n\r\n"
        "too many connections\n";
    beast::error_code ec;
    socket.non_blocking(true, ec);
    if (!ec) socket.write_some(asio::buffer(kBusy), ec);
    socket.shutdown(tcp::socket::shutdown_both, ec);
    socket.close(ec);
    return;
  }
  auto session = std::make_shared<HttpSession>(std::move(socket), http, std::move(alive));
  http.Register(session);
  session->Read();
}

}  // namespace skylane::server
