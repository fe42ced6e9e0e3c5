# skylane_server_lib (sessions, dispatcher, rooms, server) and the skylane-server daemon.
add_library(skylane_server_lib STATIC session.cpp dispatcher.cpp lockstep.cpp room.cpp server.cpp
                                      server_config.cpp event_loop.cpp map_catalog.cpp)
skylane_include_root(skylane_server_lib PUBLIC server)
target_link_libraries(skylane_server_lib PUBLIC skylane_proto skylane_core skylane_maps skylane_paths Boost::headers
                                                spdlog::spdlog Threads::Threads)
add_executable(skylane-server main.cpp)
target_link_libraries(skylane-server PRIVATE skylane_server_lib CLI11::CLI11)
# Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility> (fails in C++20
# with GCC 12); force the include for everything that uses Asio through this library.
target_compile_options(skylane_server_lib PUBLIC -include utility)
