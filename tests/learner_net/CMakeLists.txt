# A networked MARL-SA round over loopback (learner + server + two skylane-drone processes).
if(TARGET skylane-server AND TARGET skylane-drone AND TARGET skylane-learner)
  add_test(NAME learner_networked_round
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/networked_round.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(learner_networked_round PROPERTIES TIMEOUT 180)
endif()

# A networked learner whose server is SIGSTOPped gives up after --step-timeout-ms (exit 1, a
# message naming the server and the deadline) instead of waiting for ever.
if(TARGET skylane-server AND TARGET skylane-learner)
  add_test(NAME learner_step_deadline
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_step_deadline.py
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/work-deadline)
  set_tests_properties(learner_step_deadline PROPERTIES TIMEOUT 180)
endif()
