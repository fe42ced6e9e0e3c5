# Every command-line loader refuses /dev/zero and a FIFO at once, naming the file (issue 25 F7):
# maps, scenarios, weights, replays, the server config, skylane-drp's recordings, problems and
# actions, and --resume's checkpoint. Runs the real binaries under a timeout and an address-space
# cap, so a loader that streams or blocks fails instead of hanging or eating memory.
add_test(NAME local_loaders_refuse_devices_and_fifos
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_loaders.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_SOURCE_DIR}/maps/drp
                 ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(local_loaders_refuse_devices_and_fifos PROPERTIES TIMEOUT 300)
