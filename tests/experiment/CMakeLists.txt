# The experiment script (tools/experiment/run_experiment.py) on a tiny budget: per-round bounds,
# the many-drone references and the tables; about 10 s.
add_test(NAME experiment_script
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_experiment.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(experiment_script PROPERTIES TIMEOUT 300)
