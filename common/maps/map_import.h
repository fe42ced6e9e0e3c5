// Importing maps from the authors' drone-delivery environment (node.csv + edge.csv folders).
#pragma once

#include <string>

#include "common/maps/map.h"

namespace skylane {

struct DrpImportOptions {
  double step_length = 5.0;  // the authors' drone speed
  std::string name;          // defaults to the folder name
};

// Reads DIR/node.csv ("ID(ignored),x,y,z,station") and DIR/edge.csv ("from,to"). Node ids are
// the CSV row order (0..n-1); edge cost is the Euclidean length. Throws MapError naming the
// file, the line and the value.
Map ImportDrpMap(const std::string& dir, const DrpImportOptions& options = {});
// The same from the two files' contents; `dir` only names them in errors.
Map ParseDrpMap(const std::string& node_csv, const std::string& edge_csv, const std::string& dir,
                const DrpImportOptions& options = {});

}  // namespace skylane
