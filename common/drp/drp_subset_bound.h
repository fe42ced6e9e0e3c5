// A lower bound on a DRP problem's optimum from its small subsets of drones, solved exactly.
#pragma once

#include <cstdint>
#include <vector>

#include "common/core/types.h"
#include "common/drp/drp_group_search.h"

namespace skylane {

struct DrpSubsetBoundOptions {
  int time_limit = DrpConfig{}.time_limit;  // the episode's step limit
  int max_group = 3;                        // subsets of 2..max_group drones (at most 4)
  int64_t max_labels = 2'000'000;           // each subset's search stops after this many labels
  // Subsets of 4 drones: only those whose drones are linked by subsets of 2 or 3 with an excess
  // (see below), at most this many (the most promising first).
  int max_quadruples = 60;
  double cpu_seconds = 0;  // > 0: no new subset is started after this much thread CPU time
};

struct DrpSubset {
  std::vector<int> drones;
  int excess = 0;  // a proven lower bound on its optimal cost minus its drones' fewest steps
  bool proven = false;
};

struct DrpSubsetBound {
  int bound = 0;                   // the proven lower bound on the whole problem's optimal cost
  int alone = 0;                   // the sum of every drone's fewest steps (at most the time limit)
  double packing = 0;              // the fractional packing's value: bound = alone + ceil(packing)
  std::vector<DrpSubset> subsets;  // the subsets solved
};

// Every subset S of 2..max_group drones is solved alone by DrpGroupSearch (a proven lower bound
// when it stops early); with c_i the cost of drone i in an optimal plan of all drones and
// E(S) = (a lower bound on S's optimum) - (S's fewest steps), the restriction of that plan to S
// is a valid plan of S alone (removing drones removes only constraints), so
// sum_{i in S} c_i >= fewest(S) + E(S), and c_i >= fewest(i). Hence for any weights w_S >= 0
// with sum_{S containing i} w_S <= 1 for every drone i, the optimum is at least
// fewest + sum_S w_S E(S): the bound takes the best such weights (a small linear program, the
// fractional set packing, solved by the simplex method; the weights it returns are scaled until
// they are feasible in floating point, and the integral optimum is rounded up from the value less
// 1e-6). Deterministic for label budgets; cpu_seconds makes it depend on the machine.
DrpSubsetBound ComputeDrpSubsetBound(const DrpGroupSearch& search,
                                     const std::vector<NodeId>& starts,
                                     const std::vector<NodeId>& goals,
                                     const DrpSubsetBoundOptions& options = {});

// max sum_S w_S value_S subject to sum_{S containing i} w_S <= 1 for each of the `drones` rows,
// w >= 0: the best fractional packing (feasible weights, value rounded down by no more than the
// floating-point error). Exposed for its test.
double DrpFractionalPacking(int drones, const std::vector<std::vector<int>>& sets,
                            const std::vector<double>& values, std::vector<double>* weights);

}  // namespace skylane
