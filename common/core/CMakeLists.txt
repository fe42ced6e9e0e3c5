# skylane_core: types, graph, task, world (Reset/Step), the rules, rng. Standard library only.
skylane_library(core SOURCES graph.cpp rng.cpp rules.cpp task.cpp world.cpp)
