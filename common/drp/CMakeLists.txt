# skylane_drp: everything DRP (docs/DRP.md): the episode and its rule set behind World, Python's
# rounding and math.dist, the DRP map reader, the DRP planner, space-time search and optimal solver, and
# MakeWorld (a world under any rule set by name).
skylane_library(drp SOURCES drp_episode.cpp drp_group_search.cpp drp_map.cpp drp_optimal.cpp drp_planner.cpp drp_subset_bound.cpp
                            drp_rules.cpp drp_space_time.cpp python_dist.cpp python_round.cpp
                            world_factory.cpp
                DEPS skylane_core skylane_maps)
