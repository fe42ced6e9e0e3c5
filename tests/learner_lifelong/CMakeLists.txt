# skylane-learner --mode lifelong: the search baseline in lifelong episodes equals skylane-eval's
# run of the same episodes, field by field; bad combinations are refused naming the flag.
if(TARGET skylane-learner AND TARGET skylane-eval)
  add_test(NAME learner_lifelong_baseline
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lifelong.py
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/work)
  set_tests_properties(learner_lifelong_baseline PROPERTIES TIMEOUT 300 LABELS tools)
endif()
