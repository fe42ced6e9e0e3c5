# skylane_core: types, graph, task, world (Reset/Step), the rules, rng, the safe file reader.
# Standard library only (and POSIX open/fstat/read for the file reader).
skylane_library(core SOURCES drp_episode.cpp file_read.cpp graph.cpp python_round.cpp rng.cpp
                             rules.cpp task.cpp world.cpp)
