// A map in the DRP environment's layout: a map_NAME/{node,edge}.csv folder and its coordinate rule.
#pragma once

#include <string>

#include "common/drp/drp_episode.h"
#include "common/maps/map.h"

namespace skylane {

// True for the maps whose coordinates the DRP environment takes as they are (map_3x3, map_5x4,
// map_8x5, map_10x6, map_10x8, map_10x10, map_aoba00, map_aoba01); every other map's
// coordinates are longitude/latitude and get multiplied by 1e5 first.
bool DrpMapIsPlanar(const std::string& map_name);

// Loads DIR/node.csv (header row; id, x, y, ...) and DIR/edge.csv (header row; from, to) the
// way the DRP environment does: node ids are the row order, coordinates are scaled (unless
// DrpMapIsPlanar(name)) and rounded to 2 decimals like Python's round, edge cost is the
// Euclidean length between the rounded points, steps are ceil(cost / step_length). The name
// defaults to the folder's. Throws MapError naming the file, the line and the value.
Map LoadDrpMap(const std::string& dir, const std::string& name = "",
               double step_length = DrpConfig{}.speed);

// LoadDrpMap(maps_dir + "/" + map_name, map_name): the layout of `drp-maps/`-style folders.
Map LoadDrpMapNamed(const std::string& maps_dir, const std::string& map_name,
                    double step_length = DrpConfig{}.speed);

}  // namespace skylane
