add_executable(skylane-map main.cpp)
target_link_libraries(skylane-map PRIVATE skylane_maps skylane_drp CLI11::CLI11)
