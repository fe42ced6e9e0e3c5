# skylane_core: types, graph, task, the world (a facade over a rule set) and skylane's rule set,
# the rules a drone's choice depends on, rng, the safe file reader, the CPU clock and the
# median/percentile helpers. Standard library only (and POSIX open/fstat/read, clock_gettime).
skylane_library(core SOURCES cpu_clock.cpp file_read.cpp graph.cpp rng.cpp rules.cpp
                             skylane_rules.cpp stats.cpp task.cpp world.cpp world_config.cpp)
