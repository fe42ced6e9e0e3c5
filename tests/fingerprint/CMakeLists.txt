# Behaviour fingerprints of two seeded runs (the learner and the search module): moving code
# must not change a figure. Runs the real binaries; about 2 s.
add_test(NAME behaviour_fingerprints
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_fingerprints.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(behaviour_fingerprints PROPERTIES TIMEOUT 600)
