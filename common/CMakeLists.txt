# skylane_common: the pure core (world rules, search, learning, framing codec). No sockets.
file(GLOB SKYLANE_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(skylane_common STATIC ${SKYLANE_COMMON_SOURCES})
target_include_directories(skylane_common PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(skylane_common PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen Threads::Threads)
target_compile_definitions(skylane_common PUBLIC SKYLANE_MAPS_DIR="${SKYLANE_MAPS_DIR}")
