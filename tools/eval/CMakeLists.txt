# skylane-eval: every *.cpp here is part of the tool; a policy file registers itself by name.
file(GLOB SKYLANE_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(skylane-eval ${SKYLANE_EVAL_SOURCES})
target_include_directories(skylane-eval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skylane-eval PRIVATE skylane_maps skylane_drp skylane_lifelong skylane_solver skylane_learn CLI11::CLI11 spdlog::spdlog
                                           nlohmann_json::nlohmann_json)
target_link_libraries(skylane-eval PRIVATE skylane_replay)
target_compile_definitions(skylane-eval PRIVATE SKYLANE_VERSION="${PROJECT_VERSION}")
