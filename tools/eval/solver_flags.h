// The optimal solver's settings from skylane-eval's --solver-* flags (shared by --policy optimal
// and --compare-optimal).
#pragma once

#include "common/core/world.h"
#include "common/solver/optimal_solver.h"

namespace skylane::eval {

SolverOptions SolverOptionsFromFlags(const WorldConfig& world);

}  // namespace skylane::eval
