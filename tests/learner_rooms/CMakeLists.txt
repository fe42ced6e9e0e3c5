# A learner fed by many rooms (skylane-learner --server A --server B --rooms N) over loopback:
# 2 servers x 2 rooms train to the end; one room's drones or one server killed mid-run drops
# those rooms and the run finishes on the others; --rooms 1 = the single-room learner.
if(TARGET skylane-server AND TARGET skylane-drone AND TARGET skylane-learner)
  foreach(mode many drop-drones drop-server slow stall-server resume single)
    add_test(NAME learner_rooms_${mode}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_rooms.py
                     ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/work-${mode}
                     ${mode})
    set_tests_properties(learner_rooms_${mode} PROPERTIES TIMEOUT 180 LABELS tools)
  endforeach()
endif()
