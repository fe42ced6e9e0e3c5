# The experiment script (tools/experiment/run_experiment.py) on a tiny budget: per-round bounds,
# the many-drone references and the tables; about 10 s.
add_test(NAME experiment_script
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_experiment.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(experiment_script PROPERTIES TIMEOUT 300)

# The empirical (rollout) bound of run_experiment.py --bound-kind rollout|auto on near-grid9:
# kind "rollout" in bound_roundK.json, never below the exact bound on the same tasks, marked in
# RESULTS.md, kept apart from the exact bounds (--resume, --plot-only, --bound-cache); seconds.
add_test(NAME experiment_rollout_bound
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_rollout_bound.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_CURRENT_BINARY_DIR}/work-rollout-bound)
set_tests_properties(experiment_rollout_bound PROPERTIES TIMEOUT 300 LABELS tools)

# tools/experiment/bound_per_task.py on hand-written per-episode files: its summary, the task and
# both values when the files are not the same tasks, the file and line of a malformed line.
add_test(NAME experiment_bound_per_task
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_bound_per_task.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work-bound-per-task)
set_tests_properties(experiment_bound_per_task PROPERTIES TIMEOUT 60 LABELS tools)

# tools/experiment/distil_table.py on hand-written results.json files: the rows and their order,
# each cell, the targets judged, an empirical bound marked, a bad argument refused, --figure.
add_test(NAME experiment_distil_table
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_distil_table.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work-distil-table)
set_tests_properties(experiment_distil_table PROPERTIES TIMEOUT 120 LABELS tools)
