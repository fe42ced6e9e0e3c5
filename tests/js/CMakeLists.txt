# The Node.js client (client/js) against a real skylane-server on loopback: the transcript of
# seeded rooms equals the in-process C++ World's (skylane-eval --record), hashes included; the
# framing bytes; server errors. Needs Node.js >= 18 and client/js/node_modules from
# `npm ci --prefix client/js` (scripts/setup.sh runs it); without them the test fails saying so.
if(NOT TARGET skylane-server OR NOT TARGET skylane-eval)
  return()
endif()
find_program(SKYLANE_NODE node)
if(SKYLANE_NODE)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work)
  add_test(NAME js_client_transcript
           COMMAND ${SKYLANE_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/transcript_test.js)
  set_tests_properties(js_client_transcript PROPERTIES
    TIMEOUT 180 LABELS tools
    ENVIRONMENT "SKYLANE_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};SKYLANE_SOURCE_DIR=${CMAKE_SOURCE_DIR};SKYLANE_TEST_WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work")
else()
  add_test(NAME js_client_transcript
           COMMAND sh -c "echo 'js_client_transcript: node (Node.js >= 18) is not on PATH: install Node.js and npm, then run scripts/setup.sh (npm ci --prefix client/js) and re-run cmake' >&2; exit 1")
  set_tests_properties(js_client_transcript PROPERTIES LABELS tools)
endif()
