# skylane.drp.VectorEnv (common/env/drp_vector_env.h): equal to the single-episode drop-in step by
# step, and its PyTorch DQN example beating random actions; /usr/bin/python3 on build/python.
if(NOT TARGET skylane_python)
  return()
endif()
set(drp_vector_py_env "SKYLANE_PYTHON_DIR=${CMAKE_BINARY_DIR}/python"
                      "SKYLANE_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
foreach(test drp_vector_env drp_dqn_example drp_dqn_challenge)
  add_test(NAME python_${test}_test
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_${test}.py)
  set_tests_properties(python_${test}_test PROPERTIES TIMEOUT 300 LABELS unit
                       ENVIRONMENT "${drp_vector_py_env}")
endforeach()
