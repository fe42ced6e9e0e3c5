# Command-line front ends. Each tool is one binary in build/bin/.
add_executable(skylane-map map_main.cpp)
target_link_libraries(skylane-map PRIVATE skylane_common CLI11::CLI11)
