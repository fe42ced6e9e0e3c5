#include "common/maps/json_input.h"

#include <stdexcept>

namespace skylane {

int JsonDepth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

nlohmann::json ParseJsonInput(const std::string& text, const std::string& source) {
  const int depth = JsonDepth(text);
  if (depth > kMaxJsonDepth) {
    throw std::runtime_error(source + ": nesting " + std::to_string(depth) +
                             " levels deep, more than the limit of " +
                             std::to_string(kMaxJsonDepth));
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(source + ": invalid JSON: " + e.what());
  }
}

std::optional<int64_t> IntegerIn(const nlohmann::json& v, int64_t lo, int64_t hi) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (hi < 0 || u > static_cast<uint64_t>(hi)) return std::nullopt;
    const auto x = static_cast<int64_t>(u);
    if (x < lo) return std::nullopt;
    return x;
  }
  if (v.is_number_integer()) {
    const int64_t x = v.get<int64_t>();
    if (x < lo || x > hi) return std::nullopt;
    return x;
  }
  return std::nullopt;
}

std::string Excerpt(const nlohmann::json& v) {
  constexpr size_t kMax = 60;
  // Containers are summarised rather than dumped, so no rendering recurses.
  if (v.is_object()) return "an object";
  if (v.is_array()) return "an array";
  std::string s = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

}  // namespace skylane
