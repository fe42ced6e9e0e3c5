# skylane_train: training environments, the MARL-SA trainer and its baselines, presets, the
# learning-curve CSV and the greedy evaluation; under DRP rules (a DRP world, frozen DRP networks:
# drp_dqn_policy) too.
skylane_library(train SOURCES episode_record.cpp evaluation.cpp local_environment.cpp
                              distil_source.cpp drp_dqn_policy.cpp train_method.cpp trainer.cpp
                              trainer_presets.cpp
                DEPS skylane_core skylane_paths skylane_policy skylane_learn skylane_solver
                     skylane_drp Threads::Threads
                PRIVATE_DEPS nlohmann_json::nlohmann_json)
