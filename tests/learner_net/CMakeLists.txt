# A networked MARL-SA round over loopback (learner + server + two skylane-drone processes).
if(TARGET skylane-server AND TARGET skylane-drone AND TARGET skylane-learner)
  add_test(NAME learner_networked_round
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/networked_round.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(learner_networked_round PROPERTIES TIMEOUT 180)
endif()
