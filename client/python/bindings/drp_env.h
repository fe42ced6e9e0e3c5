// The DRP drop-in's extension part: skylane._core.DrpCore, one DRP episode stepped from Python.
#pragma once

#include <pybind11/pybind11.h>

namespace skylane {

// Adds DrpCore (and drp_maps_dir()) to the extension module.
void BindDrp(pybind11::module_& m);

}  // namespace skylane
