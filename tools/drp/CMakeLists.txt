# skylane-drp: replay recordings of the DRP environment, score the challenge's problems.
find_package(ZLIB REQUIRED)
file(GLOB SKYLANE_DRP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(skylane-drp ${SKYLANE_DRP_SOURCES})
target_include_directories(skylane-drp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(skylane-drp PRIVATE skylane_maps skylane_core skylane_drp skylane_paths skylane_policy
                                          skylane_solver skylane_train skylane_learn CLI11::CLI11
                                          nlohmann_json::nlohmann_json ZLIB::ZLIB)
# --policy FILE.py runs the Python drop-in's scorer (python_policy.cpp): the interpreter the
# package is built for and the build tree's package folder.
if(NOT DEFINED Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
target_compile_definitions(skylane-drp PRIVATE SKYLANE_PYTHON_EXECUTABLE="${Python3_EXECUTABLE}"
                           SKYLANE_PYTHON_PACKAGE_DIR="${CMAKE_BINARY_DIR}/python")
