# The skylane Python package (skylane._core): PettingZoo-style conformance in process and over the
# network, VectorEnv (one-shot and lifelong), the install tree, the PyTorch example and the DRP
# drop-in (skylane.drp: golden replay, a challenge submission against the C++ scorer), each a ctest
# run with Debian's /usr/bin/python3 on build/python.
if(NOT TARGET skylane_python)
  return()
endif()
set(py_env "SKYLANE_PYTHON_DIR=${CMAKE_BINARY_DIR}/python"
           "SKYLANE_SERVER=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-server"
           "SKYLANE_SOURCE_DIR=${CMAKE_SOURCE_DIR}" "SKYLANE_BUILD_DIR=${CMAKE_BINARY_DIR}")
foreach(test parallel_env vector_env lifelong_env network_env dqn_example install drp_dropin drp_submission drp_network)
  add_test(NAME python_skylane_${test}_test
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_${test}.py)
  set_tests_properties(python_skylane_${test}_test PROPERTIES TIMEOUT 300 ENVIRONMENT "${py_env}")
endforeach()
