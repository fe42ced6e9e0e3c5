# skylane_policy: the Policy interface, the search module, plan replay, the decision-time rollout
# around any policy, the episode runner and the policy-format registry drones use for relayed
# policies.
skylane_library(policy SOURCES episode_runner.cpp fleet_repair.cpp fleet_step.cpp policy_registry.cpp
                               rollout_policy.cpp search_policy.cpp
                DEPS skylane_core skylane_paths)
