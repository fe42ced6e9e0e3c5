# skylane_client (the blocking C++ client library) and the skylane-drone process.
add_library(skylane_client STATIC client.cpp policy_guard.cpp)
skylane_include_root(skylane_client PUBLIC client)
target_link_libraries(skylane_client PUBLIC skylane_proto skylane_core skylane_policy Boost::headers
                                            Threads::Threads)
# Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility>.
target_compile_options(skylane_client PUBLIC -include utility)
add_executable(skylane-drone drone_main.cpp)
target_link_libraries(skylane-drone PRIVATE skylane_client skylane_learn CLI11::CLI11 spdlog::spdlog)
