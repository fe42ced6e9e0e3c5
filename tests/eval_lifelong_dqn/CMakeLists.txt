# skylane-eval --mode lifelong --policy dqn flies the networks skylane-learner --mode lifelong
# --method marl-sa writes: on the learner's evaluation episodes it gives the learner's roundK_team
# and roundK_drone rows exactly; one-shot and lifelong weights are refused in the other mode.
if(TARGET skylane-learner AND TARGET skylane-eval)
  add_test(NAME eval_lifelong_dqn
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_eval_lifelong_dqn.py
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/work)
  set_tests_properties(eval_lifelong_dqn PROPERTIES TIMEOUT 300 LABELS tools)
endif()
