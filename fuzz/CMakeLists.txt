# Fuzz targets (targets/<name>.cpp, each one untrusted-input entry point behind
# LLVMFuzzerTestOneInput). In the normal build, fuzz_replay_<name> runs that entry point on every
# file of corpus/<name>/ (the seeds and every input a fuzzer kept or crashed on) as the ctest
# fuzz_replay.<name>, so CI guards them without clang. With -DSKYLANE_FUZZ=ON (clang only, see
# run.sh) fuzz_<name> is the libFuzzer binary. Each entry is "name|library|library...".
set(SKYLANE_FUZZ_TARGETS
    "map_json|skylane_maps" "map_drp|skylane_maps" "scenario|skylane_maps"
    "weights|skylane_learn" "replay|skylane_learn" "wire_messages|skylane_proto"
    "server_config|skylane_server_lib"
    "http_request|skylane_server_lib|skylane_replay|nlohmann_json::nlohmann_json")
foreach(pair ${SKYLANE_FUZZ_TARGETS})
  string(REPLACE "|" ";" pair ${pair})
  list(GET pair 0 name)
  list(SUBLIST pair 1 -1 lib)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/targets/${name}.cpp)
  if(SKYLANE_FUZZ)
    add_executable(fuzz_${name} ${src})
    target_link_libraries(fuzz_${name} PRIVATE ${lib})
    skylane_include_root(fuzz_${name} PRIVATE fuzz)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
  if(SKYLANE_BUILD_TESTS)
    add_executable(fuzz_replay_${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${lib})
    skylane_include_root(fuzz_replay_${name} PRIVATE fuzz)
    add_test(NAME fuzz_replay.${name}
             COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_replay.${name} PROPERTIES TIMEOUT 120 LABELS fuzz)
    add_dependencies(skylane_sanitized_tests fuzz_replay_${name})
  endif()
endforeach()
