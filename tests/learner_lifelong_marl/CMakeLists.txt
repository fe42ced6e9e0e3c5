# skylane-learner --mode lifelong --method marl-sa: a short training run on aoba43 (fixed seed)
# whose learned drone beats a random one and keeps most of the fleet rule's deliveries with no
# collision; its fleet-rule row equals skylane-eval's; --deviation-margin, --fleet-cost and
# --eval-last-round do what they say; the flags' refusals.
if(TARGET skylane-learner AND TARGET skylane-eval)
  add_test(NAME learner_lifelong_marl
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lifelong_marl.py
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/work)
  set_tests_properties(learner_lifelong_marl PROPERTIES TIMEOUT 300 LABELS tools)
endif()
