# skylane_solver: the optimal solver (CBS with joint A*), the brute-force oracle, best response.
skylane_library(solver SOURCES best_response.cpp joint_search.cpp optimal_solver.cpp
                               optimum_comparison.cpp
                DEPS skylane_core skylane_paths skylane_policy)
