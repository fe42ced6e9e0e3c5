// Test fixture: a skylane-server on loopback ephemeral ports (the protocol's and the HTTP
// viewer's), its event loop run on background threads by RunEventLoop (TestIoThreads() of them),
// as the daemon runs it.
#pragma once

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <cstdint>
#include <future>
#include <memory>
#include <thread>

#include "net_io_threads.h"
#include "server/event_loop.h"
#include "server/http_server.h"
#include "server/server.h"

namespace skylane::servertest {

class LoopServer {
 public:
  explicit LoopServer(server::ServerConfig config) {
    config.host = "127.0.0.1";
    config.port = 0;
    config.http.port = 0;
    server_ = std::make_unique<server::Server>(pool_.main(), config, pool_.contexts());
    port_ = server_->Listen();
    http_port_ = server_->http_port();
    stopped_ = done_.get_future();
    thread_ = std::thread([this] {
      escaped_ = pool_.Run(std::chrono::microseconds(0));
      done_.set_value();
    });
  }
  ~LoopServer() { Stop(); }
  LoopServer(const LoopServer&) = delete;
  LoopServer& operator=(const LoopServer&) = delete;

  // Shuts the server down (unless it stopped by itself) and joins its loop.
  void Stop() {
    if (!thread_.joinable()) return;
    if (stopped_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      boost::asio::post(server_->lobby(), [this] { server_->Shutdown("test over"); });
    }
    thread_.join();
  }
  // Runs `f` on the lobby strand (the server's own state lives there) and returns its value.
  template <class F>
  auto OnLoop(F f) {
    std::promise<decltype(f())> result;
    boost::asio::post(server_->lobby(), [&] {
      if constexpr (std::is_void_v<decltype(f())>) {
        f();
        result.set_value();
      } else {
        result.set_value(f());
      }
    });
    return result.get_future().get();
  }
  // True once the loop ran out of work (the server shut down) within `limit`.
  bool StoppedWithin(std::chrono::milliseconds limit) {
    return stopped_.wait_for(limit) == std::future_status::ready;
  }

  server::Server& server() { return *server_; }
  server::HttpServer& http() { return *server_->http(); }
  uint16_t port() const { return port_; }
  uint16_t http_port() const { return http_port_; }
  uint64_t escaped() const { return escaped_; }  // exceptions that reached the event loop

 private:
  server::IoPool pool_{nettest::TestIoThreads()};
  std::unique_ptr<server::Server> server_;
  uint16_t port_ = 0, http_port_ = 0;
  std::atomic<uint64_t> escaped_{0};
  std::promise<void> done_;
  std::future<void> stopped_;
  std::thread thread_;
};

}  // namespace skylane::servertest
