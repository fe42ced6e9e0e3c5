# One GoogleTest executable per tests/*_test.cpp. Each links skylane_common, plus skylane_proto /
# skylane_server_lib / skylane_client when the source includes a header from proto/, server/ or
# client/ (so a core test never waits on the network layers).
include(GoogleTest)
file(GLOB SKYLANE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
set(SKYLANE_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
foreach(src ${SKYLANE_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skylane_common GTest::gtest GTest::gtest_main)
  file(READ ${src} test_text)
  foreach(pair "proto/|skylane_proto" "skylane.pb.h|skylane_proto" "server/|skylane_server_lib"
               "client/|skylane_client")
    string(REPLACE "|" ";" pair ${pair})
    list(GET pair 0 include_prefix)
    list(GET pair 1 lib)
    string(FIND "${test_text}" "#include \"${include_prefix}" found)
    if(found GREATER -1 AND TARGET ${lib})
      target_link_libraries(${name} PRIVATE ${lib})
    endif()
  endforeach()
  target_compile_definitions(${name} PRIVATE
    SKYLANE_TEST_DATA_DIR="${SKYLANE_TEST_DATA_DIR}"
    SKYLANE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    SKYLANE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()

# Sub-suites with their own CMakeLists.txt (integration tests, Python client tests, ...).
file(GLOB SKYLANE_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${SKYLANE_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
