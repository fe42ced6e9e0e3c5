# skylane_solver: the optimal solver (CBS with joint A*), the fleet planner (prioritised SIPP), the
# brute-force oracle, best response and the bounded-suboptimal CBS (focal search), all under
# skylane's rules (the DRP solvers live in common/drp).
skylane_library(solver SOURCES best_response.cpp cbs_conflict.cpp cbs_timeline.cpp focal_astar.cpp focal_cbs.cpp
                               cbs_heuristic.cpp cbs_search.cpp joint_astar.cpp joint_search.cpp
                               lns_neighbourhood.cpp optimal_solver.cpp optimum_comparison.cpp
                               safe_intervals.cpp sipp_planner.cpp space_time_astar.cpp
                               space_time_search.cpp windowed_planner.cpp
                DEPS skylane_core skylane_paths skylane_policy)
