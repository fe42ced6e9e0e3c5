# skylane_learn: MLP and its kernels, Adam, replay memory, DQN, the frozen DQN policy (its shield's
# simulation; its decision-time rollout is common/policy's RolloutPolicy, its input τ
# common/features' encoder), the weights' metadata, weights files and the policy formats a drone
# understands; the lifelong fleet's learned drones (their lookahead shield in a copy of the
# lifelong world, and the greedy decision through it; they read the lifelong rules' orders).
skylane_library(learn SOURCES adam.cpp dqn.cpp dqn_format.cpp dqn_metadata.cpp dqn_policy.cpp
                              dqn_weights.cpp lifelong_dqn_policy.cpp lifelong_dqn_weights.cpp
                              lifelong_shield.cpp mlp.cpp
                              mlp_kernels.cpp replay_memory.cpp shield_simulation.cpp sum_tree.cpp
                DEPS skylane_core skylane_paths skylane_policy skylane_features Eigen3::Eigen
                PRIVATE_DEPS skylane_lifelong nlohmann_json::nlohmann_json)
