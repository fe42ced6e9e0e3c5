# skylane-learner (MARL-SA training and baselines) and skylane-learner-bench (update timing).
add_executable(skylane-learner main.cpp learner_options.cpp optimal_cache.cpp progress_log.cpp
                               recording_environment.cpp lifelong_baseline.cpp
                               lifelong_learner.cpp drp_learner.cpp)
target_link_libraries(skylane-learner PRIVATE skylane_maps skylane_solver skylane_train skylane_lifelong skylane_drp CLI11::CLI11 spdlog::spdlog
                                              nlohmann_json::nlohmann_json skylane_replay)
target_compile_definitions(skylane-learner PRIVATE SKYLANE_VERSION="${PROJECT_VERSION}")
if(TARGET skylane_client)
  # The networked mode (skylane-server room + skylane-drone processes).
  target_sources(skylane-learner PRIVATE network_environment.cpp room_environment.cpp room_pool.cpp)
  target_link_libraries(skylane-learner PRIVATE skylane_client)
  target_compile_definitions(skylane-learner PRIVATE SKYLANE_HAVE_CLIENT=1)
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(skylane-learner-bench bench_update.cpp)
  target_link_libraries(skylane-learner-bench PRIVATE skylane_maps skylane_learn benchmark::benchmark)
endif()
