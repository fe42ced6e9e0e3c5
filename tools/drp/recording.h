// A recording of DRP episodes: one JSON object per line, plain or gzip-compressed (.gz).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/core/types.h"

namespace skylane::drp {

// Any file skylane-drp reads (a recording, problems, actions, a Python score) larger than this is
// refused before it is read; a recording larger than kMaxDrpRecordingBytes once decompressed.
constexpr uint64_t kMaxDrpFileBytes = uint64_t{256} << 20;
constexpr uint64_t kMaxDrpRecordingBytes = uint64_t{1} << 30;

// The non-blank lines of FILE (.jsonl or .jsonl.gz). Throws std::runtime_error naming the file.
std::vector<std::string> ReadJsonLines(const std::string& path);

// A JSON array of node ids; throws std::runtime_error naming `where` and the bad value.
std::vector<NodeId> NodeIds(const nlohmann::json& j, const std::string& where);

}  // namespace skylane::drp
