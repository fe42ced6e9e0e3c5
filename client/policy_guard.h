// Checks on a relayed policy update before any policy is built from it: size limits, declared
// sizes against the payload's own length, and report text safe for a protobuf string.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace skylane::client {

constexpr uint64_t kDefaultMaxPolicyBytes = 16u << 20;

// nullopt when the update may be handed to the policy registry; otherwise why not. For
// "skylane.dqn.v1" (version 1) the header's layer sizes must account for exactly the bytes that
// follow, so a short payload declaring a huge layer is refused before anything is allocated.
// Other formats are only size-checked here (the registry validates their content).
std::optional<std::string> CheckPolicyUpdate(const std::string& format, std::string_view data,
                                             uint64_t max_bytes = kDefaultMaxPolicyBytes);

// `text` as printable ASCII (other bytes become '?'), at most `max_bytes` long: never echoes
// untrusted bytes into a proto3 string field (which must be valid UTF-8).
std::string PrintableText(std::string_view text, std::size_t max_bytes = 200);

}  // namespace skylane::client
