# skylane_solver: the optimal solver (CBS with joint A*), the fleet planner (prioritised SIPP), the
# brute-force oracle, best response, the bounded-suboptimal CBS (focal search), the prioritized
# planner and the optimal solver under DRP rules.
skylane_library(solver SOURCES best_response.cpp cbs_conflict.cpp cbs_timeline.cpp drp_optimal.cpp
                               drp_planner.cpp drp_space_time.cpp focal_astar.cpp focal_cbs.cpp
                               cbs_heuristic.cpp joint_astar.cpp joint_search.cpp
                               lns_neighbourhood.cpp optimal_solver.cpp optimum_comparison.cpp
                               safe_intervals.cpp sipp_planner.cpp space_time_astar.cpp
                DEPS skylane_core skylane_paths skylane_policy)
