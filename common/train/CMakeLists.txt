# skylane_train: training environments, the MARL-SA trainer and its baselines.
skylane_library(train SOURCES marl_sa.cpp
                DEPS skylane_core skylane_paths skylane_policy skylane_learn Threads::Threads)
