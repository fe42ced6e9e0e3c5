// skylane.drp.VectorEnv's extension part: skylane._core.DrpVectorCore, N DRP episodes at once.
#pragma once

#include <pybind11/pybind11.h>

namespace skylane {

// Adds DrpVectorCore to the extension module.
void BindDrpVector(pybind11::module_& m);

}  // namespace skylane
