// One connection of the viewer endpoint: HTTP requests (keep-alive, bounded, timed out), and
// the WebSocket viewer it may become (a bounded send queue; a viewer that does not read is cut).
#pragma once

#include <boost/asio.hpp>
#include <memory>

#include "server/http_server.h"

namespace skylane::server {

// Starts serving an accepted socket (admitted by `http`, which must outlive the io_context's run).
void StartHttpSession(boost::asio::ip::tcp::socket socket, HttpServer& http,
                      std::weak_ptr<bool> alive);

}  // namespace skylane::server
