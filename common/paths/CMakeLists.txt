# skylane_paths: all-pairs / per-goal shortest paths and the independent path checker.
skylane_library(paths SOURCES path_checker.cpp shortest_paths.cpp DEPS skylane_core)
