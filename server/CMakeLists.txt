# skylane_server_lib (sessions, dispatcher, rooms, server, the HTTP viewer endpoint) and the
# skylane-server daemon.
add_library(skylane_server_lib STATIC session.cpp dispatcher.cpp lockstep.cpp room.cpp room_factory.cpp server.cpp
                                      server_config.cpp event_loop.cpp map_catalog.cpp
                                      http_server.cpp http_session.cpp room_recorder.cpp
                                      client_text.cpp listen.cpp server_metrics.cpp drain.cpp
                                      episode_log.cpp)
skylane_include_root(skylane_server_lib PUBLIC server)
target_link_libraries(skylane_server_lib PUBLIC skylane_proto skylane_core skylane_drp skylane_maps skylane_paths Boost::headers
                                                spdlog::spdlog Threads::Threads
                                         PRIVATE skylane_replay nlohmann_json::nlohmann_json)
# The viewer page the HTTP endpoint serves (tools/viewer; --viewer-dir overrides it).
target_compile_definitions(skylane_server_lib PUBLIC
                           SKYLANE_VIEWER_DIR="${CMAKE_SOURCE_DIR}/tools/viewer")
target_compile_definitions(skylane_server_lib PRIVATE SKYLANE_VERSION="${PROJECT_VERSION}")
add_executable(skylane-server main.cpp)
target_link_libraries(skylane-server PRIVATE skylane_server_lib CLI11::CLI11)
# Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility> (fails in C++20
# with GCC 12); force the include for everything that uses Asio through this library.
target_compile_options(skylane_server_lib PUBLIC -include utility)
# One translation unit per 6 sources (two for the 12, one per core): every source parses and
# instantiates Asio and Beast, so this halves the library's compile time (546 -> 325 s of CPU in
# the sanitizer build).
set_target_properties(skylane_server_lib PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
