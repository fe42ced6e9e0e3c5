# MARL-SA under DRP rules end to end: skylane-learner --rules drp trains a small network on
# map_3x3, skylane-drp score --policy dqn flies it on the challenge's three 2-drone map_3x3
# problems, and refuses weights trained under skylane's rules (skylane-eval refuses the DRP ones).
# Runs the real binaries; a few seconds.
add_test(NAME drp_learner_score
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_score.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(drp_learner_score PROPERTIES TIMEOUT 600 LABELS tools)
