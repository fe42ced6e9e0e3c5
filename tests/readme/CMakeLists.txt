# The README's commands, exercised: every build/bin command in its sh blocks exists and documents
# its flags, the self-contained ones are run, and the demo script runs end to end on a tiny budget.
add_test(NAME readme_commands
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_readme.py
                 --root ${CMAKE_SOURCE_DIR} --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(readme_commands PROPERTIES TIMEOUT 300)
add_test(NAME readme_demo_script
         COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/demo.sh --episodes-per-round 30
                 --out ${CMAKE_BINARY_DIR}/demo-test-out)
set_tests_properties(readme_demo_script PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
  PASS_REGULAR_EXPRESSION "policy report from drone-1: skylane.dqn.v1 version 2 accepted.*results in"
  ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
