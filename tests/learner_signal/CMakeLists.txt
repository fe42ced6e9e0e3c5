# SIGTERM and SIGINT make skylane-learner checkpoint and exit; --resume then ends exactly where an
# uninterrupted run ends (CSV and weights byte for byte). Runs the real binary; a few seconds.
add_test(NAME learner_stops_on_signal
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_signal.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/skylane-learner ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(learner_stops_on_signal PROPERTIES TIMEOUT 600)
