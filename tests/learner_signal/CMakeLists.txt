# SIGTERM and SIGINT make skylane-learner checkpoint and exit; --resume then ends exactly where an
# uninterrupted run ends (CSV and weights byte for byte). Runs the real binary; a few seconds.
add_test(NAME learner_stops_on_signal
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_signal.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-learner ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(learner_stops_on_signal PROPERTIES TIMEOUT 600)

# SIGKILL in round 2, then --resume: summary.json (rounds[] included) equals an uninterrupted
# run's, but for train_seconds. Runs the real binary; a few seconds.
add_test(NAME learner_resume_summary
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_resume_summary.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-learner
                 ${CMAKE_CURRENT_BINARY_DIR}/work-summary)
set_tests_properties(learner_resume_summary PROPERTIES TIMEOUT 600)

# skylane-learner --mode lifelong on SIGTERM / SIGINT: MARL-SA's learner in training and in its
# evaluation, and the search baseline, exit with 128 + the signal, say where, keep the finished
# rounds' weights and write no summary. Runs the real binary; a few seconds.
add_test(NAME learner_lifelong_stops_on_signal
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lifelong_signal.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-learner
                 ${CMAKE_CURRENT_BINARY_DIR}/work-lifelong)
set_tests_properties(learner_lifelong_stops_on_signal PROPERTIES TIMEOUT 900 LABELS tools)
