# The server as a service, with its real binaries on loopback: a real Prometheus scrapes /metrics
# while drones fly (Debian's prometheus package, installed by scripts/setup.sh), and SIGTERM
# drains (episodes finish, every client gets a goodbye, exit 0; a second SIGTERM exits at once).
add_test(NAME server_prometheus_scrape
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_prometheus.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/prometheus)
set_tests_properties(server_prometheus_scrape PROPERTIES TIMEOUT 120)
add_test(NAME server_sigterm_drain
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_sigterm.py
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/sigterm)
set_tests_properties(server_sigterm_drain PROPERTIES TIMEOUT 120)
