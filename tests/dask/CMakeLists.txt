# The experiment and the sweep on a real Dask cluster: a dask-scheduler and two dask-workers on
# loopback (ports the kernel picks, --nthreads 1, killed at the end) run
# tools/experiment/run_experiment.py --setting tiny (one worker killed mid-run) and
# tools/sweep/sweep.py (every cell's first attempt killed), each checked equal to the same run on
# this machine. Skipped (exit 77) where Debian's python3-distributed is not installed.
add_test(NAME dask_experiment
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dask_experiment.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_CURRENT_BINARY_DIR}/experiment)
set_tests_properties(dask_experiment PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS tools)
add_test(NAME dask_sweep
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dask_sweep.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_CURRENT_BINARY_DIR}/sweep)
set_tests_properties(dask_sweep PROPERTIES TIMEOUT 200 SKIP_RETURN_CODE 77 LABELS tools)
