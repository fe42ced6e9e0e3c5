# Benchmarks (issue 7): Google Benchmark binaries and helpers, run by tools/bench/run_all.sh.
# Never part of ctest: benchmarks do not assert on time.
if(NOT SKYLANE_BUILD_BENCHMARKS)
  return()
endif()
find_package(benchmark REQUIRED)

function(skylane_bench name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skylane_maps skylane_policy benchmark::benchmark ${ARGN})
endfunction()

skylane_bench(skylane-bench-world bench_world.cpp)

# The search benchmark needs the search module (common/paths/shortest_paths.h, common/policy/search_policy.h).
if(EXISTS ${CMAKE_SOURCE_DIR}/common/paths/shortest_paths.h)
  add_executable(skylane-bench-paths bench_paths.cpp)
  target_link_libraries(skylane-bench-paths PRIVATE skylane_maps skylane_paths CLI11::CLI11)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/common/policy/search_policy.h)
  skylane_bench(skylane-bench-search bench_search.cpp)
endif()

# The DQN benchmark needs the learning core (common/learn/dqn.h, common/features/encoder.h).
if(EXISTS ${CMAKE_SOURCE_DIR}/common/learn/dqn.h AND EXISTS ${CMAKE_SOURCE_DIR}/common/features/encoder.h)
  skylane_bench(skylane-bench-dqn bench_dqn.cpp skylane_learn)
endif()

# The network benchmark needs the client library and the server (it starts skylane-server).
if(TARGET skylane_client AND TARGET skylane-server)
  add_executable(skylane-bench-net bench_net.cpp)
  target_link_libraries(skylane-bench-net PRIVATE skylane_client skylane_maps CLI11::CLI11)
  add_dependencies(skylane-bench-net skylane-server)
endif()
