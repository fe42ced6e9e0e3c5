# One GoogleTest executable per tests/*_test.cpp. Each links the libraries whose headers it
# includes directly (common/<lib>/ -> skylane_<lib>; proto/, server/, client/ -> their libraries)
# and nothing else, so a world test never links the DQN and never waits on the network layers.
include(GoogleTest)
# Tests build WorldConfig and other option structs with (designated) aggregate initializers that
# leave the remaining members to their default member initializers, as those structs are meant to
# be used; GCC 12's -Wextra still warns on that (GCC 13 stops for designated initializers).
add_compile_options(-Wno-missing-field-initializers)
# The test sources themselves at -O1 (the libraries they test keep the build type's flags): a
# GoogleTest file spends its time in the code it links, and -O1 compiles it in about 60% of
# -O3's time.
add_compile_options(-O1)
file(GLOB SKYLANE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# CI's sanitizer pass (.ci/run, ASan + UBSan) builds and runs these (with the fuzz-corpus
# replays): the world and its rules, the map, scenario, replay and weights readers, the codec,
# the lockstep, the server and its HTTP/WebSocket viewer, the network tests. The solvers and the
# learning tests, which read no untrusted input and take most of a sanitized run's time, run in
# the Release pass only.
set(SKYLANE_SANITIZED_TESTS
    world_test rules_test rule_set_test drp_episode_test map_test drp_map_test scenario_test
    shortest_paths_test path_checker_test replay_test encoder_test dqn_policy_test
    frame_codec_test lockstep_test
    server_bad_input_test server_hostile_test server_config_test server_map_request_test
    room_recorder_test net_transcript_test net_latency_test net_policy_guard_test
    server_lifelong_test
    http_viewer_test file_read_test server_hardening_test client_stall_test listen_test
    server_metrics_test server_drain_test lockstep_log_test net_swarm_test net_rooms_threads_test)
set(SKYLANE_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
foreach(src ${SKYLANE_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  file(READ ${src} test_text)
  foreach(pair "common/core/|skylane_core" "common/maps/|skylane_maps" "common/drp/|skylane_drp"
               "common/lifelong/|skylane_lifelong"
               "common/paths/|skylane_paths"
               "common/policy/|skylane_policy" "common/features/|skylane_features"
               "common/solver/|skylane_solver"
               "common/learn/|skylane_learn" "common/train/|skylane_train"
               "common/replay/|skylane_replay" "common/env/|skylane_env" "proto/|skylane_proto"
               "skylane.pb.h|skylane_proto" "server/|skylane_server_lib"
               "client/|skylane_client")
    string(REPLACE "|" ";" pair ${pair})
    list(GET pair 0 include_prefix)
    list(GET pair 1 lib)
    string(FIND "${test_text}" "#include \"${include_prefix}" found)
    if(found GREATER -1 AND TARGET ${lib})
      target_link_libraries(${name} PRIVATE ${lib})
    endif()
  endforeach()
  target_compile_definitions(${name} PRIVATE
    SKYLANE_TEST_DATA_DIR="${SKYLANE_TEST_DATA_DIR}"
    SKYLANE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    SKYLANE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # One ctest label per test (gtest_discover_tests takes one value): sanitize for the tests of
  # the list above, tools for a test that runs a built tool (SKYLANE_BIN_DIR), unit otherwise.
  string(FIND "${test_text}" "SKYLANE_BIN_DIR" runs_tools)
  if(name IN_LIST SKYLANE_SANITIZED_TESTS)
    set(label sanitize)
    add_dependencies(skylane_sanitized_tests ${name})
  elseif(runs_tools GREATER -1)
    set(label tools)
  else()
    set(label unit)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS ${label})
endforeach()

# Sub-suites with their own CMakeLists.txt (integration tests, Python client tests, ...).
file(GLOB SKYLANE_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${SKYLANE_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
