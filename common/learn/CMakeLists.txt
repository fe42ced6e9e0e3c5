# skylane_learn: MLP and its kernels, Adam, replay memory, DQN, the encoder, the frozen DQN policy
# and its decision-time rollout.
skylane_library(learn SOURCES adam.cpp decision_lookahead.cpp dqn.cpp dqn_policy.cpp encoder.cpp
                              mlp.cpp mlp_kernels.cpp replay_memory.cpp sum_tree.cpp
                DEPS skylane_core skylane_paths skylane_policy Eigen3::Eigen
                PRIVATE_DEPS nlohmann_json::nlohmann_json)
