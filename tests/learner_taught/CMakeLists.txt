# skylane-learner with the best-response teacher in every round, DAgger and the automatic
# lookahead shield, end to end: what summary.json says the teacher did adds up, a run is
# reproducible from its seed, flags that need the teacher are refused without it, and --plan-depth
# is written into the weights and never makes round 1 costlier. Runs the
# real binary; a few seconds.
add_test(NAME learner_taught
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_taught.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-learner ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(learner_taught PROPERTIES TIMEOUT 600)
