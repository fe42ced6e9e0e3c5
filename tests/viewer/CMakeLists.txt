# Replay files and the viewer end to end (record, check, tamper, render, headless Chromium).
add_test(NAME replay_and_viewer
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_viewer.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(replay_and_viewer PROPERTIES TIMEOUT 300)
