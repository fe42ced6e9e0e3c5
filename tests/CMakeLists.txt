# One GoogleTest executable per tests/*_test.cpp; each links every project library it may need.
include(GoogleTest)
file(GLOB SKYLANE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
set(SKYLANE_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
foreach(src ${SKYLANE_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skylane_common GTest::gtest GTest::gtest_main)
  foreach(lib skylane_proto skylane_server_lib skylane_client)
    if(TARGET ${lib})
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
