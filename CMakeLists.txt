cmake_minimum_required(VERSION 3.25)
project(skylane VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SKYLANE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SKYLANE_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; implies SKYLANE_SANITIZE)" OFF)
option(SKYLANE_BUILD_TESTS "Build the test suite" ON)
option(SKYLANE_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(SKYLANE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SKYLANE_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
  endif()
  set(SKYLANE_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(SKYLANE_SANITIZE)
  # GCC's and clang's -fsanitize=undefined leave float-cast-overflow out (a double too large for
  # the int it is converted to); it is named explicitly. Any finding stops the program.
  set(SKYLANE_SANITIZERS address,undefined,float-cast-overflow)
  add_compile_options(-fsanitize=${SKYLANE_SANITIZERS} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SKYLANE_SANITIZERS})
endif()

find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)

# Where the shipped maps live (tests and tools find them through this, never through the cwd).
set(SKYLANE_MAPS_DIR ${CMAKE_SOURCE_DIR}/maps)

# Every library gets an include root of its own, build/include/<folder> holding one symlink
# <folder> -> the source folder, handed to its dependents by target_link_libraries. A source file
# therefore sees the headers of its own library and of the libraries it links, and nothing else:
# an include of a library it does not link is a "file not found" build error.
function(skylane_include_root target scope folder)
  set(root ${CMAKE_BINARY_DIR}/include/${folder})
  get_filename_component(parent ${root}/${folder} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  if(NOT EXISTS ${root}/${folder})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  endif()
  target_include_directories(${target} ${scope} ${root})
endfunction()

add_subdirectory(common)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(client/python)
add_subdirectory(tools)
if(SKYLANE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # The tests of what untrusted input and the network reach, and the fuzz-corpus replays (ctest
  # labels sanitize and fuzz, tests/CMakeLists.txt): CI's sanitizer pass builds only these.
  add_custom_target(skylane_sanitized_tests)
  add_subdirectory(tests)
endif()
if(SKYLANE_BUILD_TESTS OR SKYLANE_FUZZ)
  add_subdirectory(fuzz)
endif()
