// Untrusted JSON text: parsing with a bounded nesting depth, integers checked before conversion.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace skylane {

// Deeper documents are refused before parsing: nothing downstream (dump, error messages) may
// recurse on a depth an input chooses.
constexpr int kMaxJsonDepth = 64;

// Parses `text`; throws std::runtime_error "SOURCE: ..." on invalid JSON or nesting deeper than
// kMaxJsonDepth (found by a linear scan, without recursion).
nlohmann::json ParseJsonInput(const std::string& text, const std::string& source);

// The deepest nesting of arrays and objects in `text` (strings skipped), 0 for a scalar.
int JsonDepth(const std::string& text);

// The value when `v` is a JSON integer in [lo, hi]; nullopt for anything else (0.9, 6.9e67, "3").
std::optional<int64_t> IntegerIn(const nlohmann::json& v, int64_t lo, int64_t hi);

// A short, single-line rendering of `v` for error messages (at most ~60 characters).
std::string Excerpt(const nlohmann::json& v);

}  // namespace skylane
