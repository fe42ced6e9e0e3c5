# skylane_paths: all-pairs / per-goal shortest paths, the remaining-cost bound and the independent
# path checker.
skylane_library(paths SOURCES path_checker.cpp remaining_cost.cpp shortest_paths.cpp DEPS skylane_core)
