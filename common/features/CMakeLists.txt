# skylane_features: what a learning drone observes without the network: the encoder τ (coll(V),
# tasks, positions, the search module's hint) as a sparse vector. Used by the DQN (learn) and by
# the observation arrays of the Python VectorEnv (env), which so need neither Eigen nor the DQN;
# drp_encoder: the same τ with drones placed by their DRP points (MARL-SA under DRP rules).
skylane_library(features SOURCES drp_encoder.cpp encoder.cpp lifelong_encoder.cpp
                 DEPS skylane_core skylane_paths skylane_policy skylane_drp)
