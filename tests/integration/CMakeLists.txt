# Integration tests: the real skylane-server / skylane-drone binaries and the Python client on
# loopback, ephemeral ports, bounded in time.
add_executable(net_integration_test net_integration_test.cpp)
target_link_libraries(net_integration_test PRIVATE skylane_client skylane_proto skylane_maps
                                                   GTest::gtest GTest::gtest_main)
target_compile_definitions(net_integration_test PRIVATE
  SKYLANE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  SKYLANE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SKYLANE_PB2_DIR="${SKYLANE_PYTHON_PB2_DIR}"
  SKYLANE_PYTHON="/usr/bin/python3")
add_dependencies(net_integration_test skylane-server skylane-drone skylane_proto_python)
gtest_discover_tests(net_integration_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The Python client's ParallelEnv API against the real server (Debian's /usr/bin/python3 has
# python3-protobuf; a python3 earlier on PATH may not).
add_test(NAME python_parallel_env_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_env_test.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-server)
set_tests_properties(python_parallel_env_test PROPERTIES TIMEOUT 120
                     ENVIRONMENT "SKYLANE_PB2_DIR=${SKYLANE_PYTHON_PB2_DIR}")
