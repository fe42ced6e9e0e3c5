// A map: a named graph plus the id each node had in its file and free-form metadata.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/core/graph.h"

namespace skylane {

struct Map {
  std::string name;
  std::shared_ptr<const Graph> graph;
  std::vector<std::string> file_ids;  // file_ids[dense id] = the node's id in its file
  std::string metadata_json = "{}";   // the file's "metadata" object, verbatim
  std::string source;                 // the path it was loaded from (or "<string>")
};

}  // namespace skylane
