# The DRP regression: skylane-drp replays every episode recorded from the reference DRP
# environment (tests/data/drp/golden-1.jsonl.gz, 150 episodes) and must find them identical; a
# recording with one position changed by 0.01 must be reported, with its episode, step and field.
set(drp_data ${CMAKE_SOURCE_DIR}/tests/data/drp)
set(drp_maps ${CMAKE_SOURCE_DIR}/maps/drp)
add_test(NAME drp_replay_golden
         COMMAND $<TARGET_FILE:skylane-drp> replay ${drp_data}/golden-1.jsonl.gz --maps ${drp_maps})
set_tests_properties(drp_replay_golden PROPERTIES
  PASS_REGULAR_EXPRESSION "^150/150 episodes identical" TIMEOUT 120)
add_test(NAME drp_replay_reports_a_difference
         COMMAND $<TARGET_FILE:skylane-drp> replay ${drp_data}/mutated-xy.jsonl --maps ${drp_maps})
set_tests_properties(drp_replay_reports_a_difference PROPERTIES
  PASS_REGULAR_EXPRESSION "first difference: episode 1 .* step 3 field xy\\[0\\]\\[0\\]: recorded 4.62, skylane 4.61"
  TIMEOUT 60)
# The challenge's scorer runs end to end on the 30 shipped problems (the search module: fast).
add_test(NAME drp_score_search
         COMMAND $<TARGET_FILE:skylane-drp> score --policy search --episodes 1
                 --problems ${drp_maps}/problems.json --maps ${drp_maps})
set_tests_properties(drp_score_search PROPERTIES
  PASS_REGULAR_EXPRESSION "final cost [0-9.]+, lower bound 7304, ratio" TIMEOUT 120)
# The planner's plans of the ten map_3x3 problems, written with --actions-out, replay through the
# DRP world without a collision and with every drone arriving, at the cost the scorer reported.
add_test(NAME drp_score_planner_3x3
         COMMAND $<TARGET_FILE:skylane-drp> score --policy planner --episodes 2
                 --problems ${drp_data}/problems-3x3.json --maps ${drp_maps}
                 --actions-out ${CMAKE_CURRENT_BINARY_DIR}/planner-3x3-actions.json)
set_tests_properties(drp_score_planner_3x3 PROPERTIES
  PASS_REGULAR_EXPRESSION "final cost 264.0, lower bound 255, ratio [0-9.]+, episodes with a collision 0"
  FIXTURES_SETUP drp_planner_3x3_actions TIMEOUT 120)
add_test(NAME drp_check_planner_3x3_actions
         COMMAND $<TARGET_FILE:skylane-drp> check-actions
                 ${CMAKE_CURRENT_BINARY_DIR}/planner-3x3-actions.json
                 --problems ${drp_data}/problems-3x3.json --maps ${drp_maps})
set_tests_properties(drp_check_planner_3x3_actions PROPERTIES
  PASS_REGULAR_EXPRESSION "^10 problems replayed: 0 with a collision, 10 with every drone arrived, final cost 264.0"
  FIXTURES_REQUIRED drp_planner_3x3_actions TIMEOUT 60)
# A collision in an actions file is found: the random policy's actions collide.
add_test(NAME drp_score_random_3x3
         COMMAND $<TARGET_FILE:skylane-drp> score --policy random --episodes 1
                 --problems ${drp_data}/problems-3x3.json --maps ${drp_maps}
                 --actions-out ${CMAKE_CURRENT_BINARY_DIR}/random-3x3-actions.json)
set_tests_properties(drp_score_random_3x3 PROPERTIES FIXTURES_SETUP drp_random_3x3_actions
  TIMEOUT 60)
add_test(NAME drp_check_random_3x3_actions
         COMMAND $<TARGET_FILE:skylane-drp> check-actions
                 ${CMAKE_CURRENT_BINARY_DIR}/random-3x3-actions.json
                 --problems ${drp_data}/problems-3x3.json --maps ${drp_maps})
set_tests_properties(drp_check_random_3x3_actions PROPERTIES
  PASS_REGULAR_EXPRESSION "with a collision.*first collision: problem [0-9]+ step [0-9]+"
  FIXTURES_REQUIRED drp_random_3x3_actions TIMEOUT 60)
# The planner's joint actions for all 30 problems (skylane-drp score --policy planner
# --actions-out, docs/DRP.md) replay through the DRP world: no collision, the published cost.
add_test(NAME drp_check_planner_actions
         COMMAND $<TARGET_FILE:skylane-drp> check-actions ${drp_data}/planner-actions.json
                 --problems ${drp_maps}/problems.json --maps ${drp_maps})
set_tests_properties(drp_check_planner_actions PROPERTIES
  PASS_REGULAR_EXPRESSION "^30 problems replayed: 0 with a collision, 22 with every drone arrived, final cost 8284.0"
  TIMEOUT 60)
# The cases A-E of docs/DRP.md ("Where the reference surprised us"), each recorded from the
# reference environment on the small constructed maps beside the recordings
# (tests/data/drp/reference-cases/, made by tools/drp/differential.py --record): replayed like
# golden-1, every episode must be identical.
set(drp_cases ${drp_data}/reference-cases)
foreach(case a b c d e)
  add_test(NAME drp_replay_reference_case_${case}
           COMMAND $<TARGET_FILE:skylane-drp> replay ${drp_cases}/case-${case}.jsonl.gz
                   --maps ${drp_cases})
  set_tests_properties(drp_replay_reference_case_${case} PROPERTIES
    PASS_REGULAR_EXPRESSION "^4/4 episodes identical" TIMEOUT 60)
endforeach()
if(TARGET skylane_python)
  # The challenge's example policy (policy/policy.py of the challenge: `import gym`, random
  # available actions), unmodified, scores through skylane-drp score --policy FILE.py.
  add_test(NAME drp_score_example_policy
           COMMAND $<TARGET_FILE:skylane-drp> score
                   --policy ${drp_data}/example-policy/policy.py --episodes 1
                   --problems ${drp_data}/problems-3x3.json --maps ${drp_maps})
  set_tests_properties(drp_score_example_policy PROPERTIES
    PASS_REGULAR_EXPRESSION "final cost [0-9.]+, lower bound 255, ratio"
    ENVIRONMENT "SKYLANE_PYTHON_DIR=${CMAKE_BINARY_DIR}/python" TIMEOUT 120)
  # The drop-in against the same recordings, the differential test's repros, the gym stand-in.
  add_test(NAME python_skylane_drp_reference_cases_test
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/python/test_drp_reference_cases.py)
  set_tests_properties(python_skylane_drp_reference_cases_test PROPERTIES TIMEOUT 120
    ENVIRONMENT "SKYLANE_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;SKYLANE_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()
