# skylane_core: types, graph, task, world (Reset/Step), the rules, rng. Standard library only.
skylane_library(core SOURCES drp_episode.cpp graph.cpp python_round.cpp rng.cpp rules.cpp task.cpp
                      world.cpp)
