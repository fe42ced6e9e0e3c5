# skylane-drp: replay recordings of the DRP environment, score the challenge's problems.
find_package(ZLIB REQUIRED)
file(GLOB SKYLANE_DRP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(skylane-drp ${SKYLANE_DRP_SOURCES})
target_include_directories(skylane-drp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skylane-drp PRIVATE skylane_maps skylane_core skylane_paths skylane_policy
                                          skylane_solver CLI11::CLI11
                                          nlohmann_json::nlohmann_json ZLIB::ZLIB)
