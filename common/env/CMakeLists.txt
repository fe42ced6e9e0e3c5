# skylane_env: N worlds stepped together on a small thread pool, with the observation arrays
# (compact per-drone features or the paper's τ) and action masks a Python learner reads. τ comes
# from common/features, so neither this library nor the Python module links Eigen or the DQN.
skylane_library(env SOURCES observation.cpp thread_pool.cpp vector_env.cpp
                DEPS skylane_core skylane_paths skylane_policy skylane_features skylane_lifelong
                Threads::Threads)
