// The executor a room or the lobby runs on: a strand of the server's io_context, so that one
// room's handlers never run at the same time as each other while rooms run on several threads.
#pragma once

#include <boost/asio.hpp>

namespace skylane::server {

using Strand = boost::asio::strand<boost::asio::io_context::executor_type>;

}  // namespace skylane::server
