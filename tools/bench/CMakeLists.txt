# Benchmarks (issue 7): Google Benchmark binaries and helpers, run by tools/bench/run_all.sh.
# Never part of ctest: benchmarks do not assert on time.
if(NOT SKYLANE_BUILD_BENCHMARKS)
  return()
endif()
find_package(benchmark REQUIRED)

function(skylane_bench name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skylane_common benchmark::benchmark ${ARGN})
endfunction()

skylane_bench(skylane-bench-world bench_world.cpp)

# The search benchmark needs the search module (common/shortest_paths.h, common/search_policy.h).
if(EXISTS ${CMAKE_SOURCE_DIR}/common/shortest_paths.h)
  add_executable(skylane-bench-paths bench_paths.cpp)
  target_link_libraries(skylane-bench-paths PRIVATE skylane_common CLI11::CLI11)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/common/search_policy.h)
  skylane_bench(skylane-bench-search bench_search.cpp)
endif()

# The DQN benchmark needs the learning core (common/dqn.h, common/encoder.h).
if(EXISTS ${CMAKE_SOURCE_DIR}/common/dqn.h AND EXISTS ${CMAKE_SOURCE_DIR}/common/encoder.h)
  skylane_bench(skylane-bench-dqn bench_dqn.cpp)
endif()

# The network benchmark needs the client library and the server (it starts skylane-server).
if(TARGET skylane_client AND TARGET skylane-server)
  add_executable(skylane-bench-net bench_net.cpp)
  target_link_libraries(skylane-bench-net PRIVATE skylane_client CLI11::CLI11)
  add_dependencies(skylane-bench-net skylane-server)
endif()
