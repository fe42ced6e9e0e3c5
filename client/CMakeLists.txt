# skylane_client (blocking C++ client library + policy registry) and the skylane-drone process.
add_library(skylane_client STATIC client.cpp policy_registry.cpp)
target_include_directories(skylane_client PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(skylane_client PUBLIC skylane_proto skylane_common Boost::headers
                                            Threads::Threads)
# Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility>.
target_compile_options(skylane_client PUBLIC -include utility)
add_executable(skylane-drone drone_main.cpp)
target_link_libraries(skylane-drone PRIVATE skylane_client CLI11::CLI11 spdlog::spdlog)
