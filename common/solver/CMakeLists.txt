# skylane_solver: the optimal solver (CBS with joint A*), the fleet planner (prioritised SIPP), the
# brute-force oracle, best response, the prioritized planner under DRP rules.
skylane_library(solver SOURCES best_response.cpp cbs_conflict.cpp cbs_timeline.cpp drp_planner.cpp
                               joint_astar.cpp joint_search.cpp optimal_solver.cpp
                               focal_astar.cpp focal_cbs.cpp optimum_comparison.cpp safe_intervals.cpp sipp_planner.cpp
                               space_time_astar.cpp
                DEPS skylane_core skylane_paths skylane_policy)
