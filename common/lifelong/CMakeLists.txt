# skylane_lifelong: lifelong delivery (docs/LIFELONG.md): orders from a seeded stream or a file,
# the assignment rules, and the lifelong mode of skylane's rule set behind World.
skylane_library(lifelong SOURCES assigner.cpp lifelong_rules.cpp order.cpp
                DEPS skylane_core skylane_paths PRIVATE_DEPS nlohmann_json::nlohmann_json)
