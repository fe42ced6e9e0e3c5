# Replay files and the viewer end to end (record, check, tamper, render, headless Chromium).
add_test(NAME replay_and_viewer
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_viewer.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(replay_and_viewer PROPERTIES TIMEOUT 300)
# The viewer page against a live server room (skylane-server --http-port, a paced Python agent).
add_test(NAME viewer_live_room
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_live_viewer.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/live)
set_tests_properties(viewer_live_room PROPERTIES TIMEOUT 300)
