// Text that came from a client, made safe to put into JSON, protobuf strings and log lines.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace skylane::server {

// `text` with every byte sequence that is not well-formed UTF-8 (stray continuation bytes,
// overlong forms, surrogates, code points past U+10FFFF, truncated sequences) replaced by U+FFFD.
std::string ValidUtf8(std::string_view text);

// For a log line: ValidUtf8, control characters written as \xNN, cut to `max_bytes` (at a
// character boundary, with "..." appended when cut).
std::string Printable(std::string_view text, std::size_t max_bytes = 80);

}  // namespace skylane::server
