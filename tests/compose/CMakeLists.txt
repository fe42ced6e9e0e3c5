# The docker-compose topology, checked without a Docker engine: the file validates, and every
# command in it exists in build/bin (or the repo) and accepts the flags it is given.
find_program(DOCKER_COMPOSE docker-compose)
if(DOCKER_COMPOSE)
  add_test(NAME docker_compose_topology
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_compose.py
                   --root ${CMAKE_SOURCE_DIR} --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                   --docker-compose ${DOCKER_COMPOSE})
  set_tests_properties(docker_compose_topology PROPERTIES TIMEOUT 120)
endif()
