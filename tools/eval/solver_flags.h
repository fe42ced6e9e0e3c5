// The optimal solver's settings from skylane-eval's --solver-* flags (shared by --policy optimal
// and --compare-optimal).
#pragma once

#include "common/optimal_solver.h"
#include "common/world.h"

namespace skylane::eval {

SolverOptions SolverOptionsFromFlags(const WorldConfig& world);

}  // namespace skylane::eval
