// The optimal solver's settings from skylane-eval's --solver-* flags (shared by --policy optimal
// and --compare-optimal), and the search module's from --search-rule/--search-beta (shared by
// --policy search and the search drones of --policy best-response).
#pragma once

#include <string>

#include "common/core/world.h"
#include "common/policy/search_policy.h"
#include "common/solver/optimal_solver.h"

namespace skylane::eval {

SolverOptions SolverOptionsFromFlags(const WorldConfig& world);
SearchConfig SearchConfigFromFlags(const WorldConfig& world);
// --search-rule's value when it was given on the command line, "" when it was not.
std::string SearchRuleFlagGiven();
// --gridlock-repair's value when it was given on the command line, "" when it was not.
std::string GridlockRepairFlagGiven();

}  // namespace skylane::eval
