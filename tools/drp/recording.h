// A recording of DRP episodes: one JSON object per line, plain or gzip-compressed (.gz).
#pragma once

#include <string>
#include <vector>

namespace skylane::drp {

// The non-blank lines of FILE (.jsonl or .jsonl.gz). Throws std::runtime_error naming the file.
std::vector<std::string> ReadJsonLines(const std::string& path);

}  // namespace skylane::drp
