# skylane_env: N worlds stepped together on a small thread pool, with the observation arrays
# (compact per-drone features or the paper's τ) and action masks a Python learner reads.
# Also the batched DRP episodes (drp_vector_env.h) of skylane.drp.VectorEnv. τ comes
# from common/features, so neither this library nor the Python module links Eigen or the DQN.
skylane_library(env SOURCES drp_vector_env.cpp observation.cpp thread_pool.cpp vector_env.cpp
                            world_batch.cpp
                DEPS skylane_core skylane_drp skylane_paths skylane_policy skylane_features skylane_lifelong
                Threads::Threads)
