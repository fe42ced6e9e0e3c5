# Swarm observations (protocol 1.4) from Python: the network ParallelEnv and skylane.drp's remote
# mode give the same results over the old (per drone) and new (swarm, deltas) messages, and the
# Python client's SwarmState detects a gap and resynchronises. Run with Debian's /usr/bin/python3.
if(NOT TARGET skylane_python)
  return()
endif()
add_test(NAME python_skylane_swarm_network_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_swarm_network.py)
set_tests_properties(python_skylane_swarm_network_test PROPERTIES TIMEOUT 300 ENVIRONMENT
  "SKYLANE_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;SKYLANE_SERVER=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-server;SKYLANE_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
