# skylane-learner --distil rollout end to end: summary.json's distillation counts add up (with the
# teacher sharing the rounds), two runs with the same seed write the same weights, the default run
# is unchanged by the flags' presence elsewhere, and every bad value or missing companion flag is
# refused with a message that names it. Runs the real binary; a few seconds.
add_test(NAME learner_distil
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_distil.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-learner ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(learner_distil PROPERTIES TIMEOUT 600 LABELS tools)
