# The skylane Python package: the pybind11 extension skylane._core (the world in process, the
# batched VectorEnv) plus the pure-Python sources, assembled in <build>/python/ next to
# skylane_pb2.py so that `PYTHONPATH=build/python /usr/bin/python3 -c 'import skylane'` works, and
# installed by `cmake --install` into SKYLANE_PYTHON_INSTALL_DIR.
#
# The extension is built for Debian's /usr/bin/python3 (it has python3-numpy, python3-protobuf),
# not for a python3 that comes first on PATH.
if(SKYLANE_SANITIZE)
  # An ASan-instrumented extension only loads into a python3 started with the sanitizer runtime
  # preloaded, and the interpreter's own allocations would drown leak detection: the sanitizer
  # build (CI's second pass) tests the C++ binaries; the package is tested in the normal build.
  message(STATUS "skylane: SKYLANE_SANITIZE is on, so the Python extension (and its python_* "
                 "ctests) is not built in this build")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development)
if(Python3_FOUND)
  set(PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE FILEPATH "Python for pybind11" FORCE)
  find_package(pybind11 CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "skylane: Python 3 development files or pybind11 not found; the Python package "
                  "is not built (bash scripts/setup.sh installs pybind11-dev and python3-dev)")
  return()
endif()

# Static libraries linked into a shared module must be position independent.
set_property(TARGET skylane_core skylane_maps skylane_drp skylane_paths skylane_policy
                    skylane_features skylane_lifelong skylane_env
             PROPERTY POSITION_INDEPENDENT_CODE ON)

set(SKYLANE_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/skylane)
# NO_EXTRAS: no link-time optimisation (slow to link on a small machine, nothing to gain here).
pybind11_add_module(skylane_python MODULE NO_EXTRAS bindings/module.cpp bindings/drp_env.cpp
                    bindings/drp_vector_env.cpp)
set_target_properties(skylane_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${SKYLANE_PYTHON_PACKAGE_DIR})
target_link_libraries(skylane_python PRIVATE skylane_env skylane_lifelong skylane_maps skylane_drp
                                            skylane_paths skylane_core)

# The pure-Python sources (skylane/ and its subpackages such as skylane/drp/), copied into the
# build tree's package (re-copied when they change).
file(GLOB_RECURSE SKYLANE_PY_SOURCES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/skylane
     ${CMAKE_CURRENT_SOURCE_DIR}/skylane/*.py)
set(copied)
foreach(rel ${SKYLANE_PY_SOURCES})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/skylane/${rel})
  set(dst ${SKYLANE_PYTHON_PACKAGE_DIR}/${rel})
  add_custom_command(OUTPUT ${dst} COMMAND ${CMAKE_COMMAND} -E copy ${src} ${dst}
                     DEPENDS ${src} COMMENT "Copying ${rel} into build/python/skylane")
  list(APPEND copied ${dst})
endforeach()
set(dst ${CMAKE_BINARY_DIR}/python/skylane_client.py)
add_custom_command(OUTPUT ${dst}
                   COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/skylane_client.py ${dst}
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/skylane_client.py
                   COMMENT "Copying skylane_client.py into build/python")
list(APPEND copied ${dst})
add_custom_target(skylane_python_sources ALL DEPENDS ${copied})
add_dependencies(skylane_python skylane_python_sources skylane_proto_python)

set(SKYLANE_PYTHON_INSTALL_DIR
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "Where cmake --install puts the skylane package (relative to the prefix)")
install(TARGETS skylane_python LIBRARY DESTINATION ${SKYLANE_PYTHON_INSTALL_DIR}/skylane)
foreach(rel ${SKYLANE_PY_SOURCES})
  get_filename_component(sub ${rel} DIRECTORY)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/skylane/${rel}
          DESTINATION ${SKYLANE_PYTHON_INSTALL_DIR}/skylane/${sub})
endforeach()
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/skylane_client.py ${SKYLANE_PYTHON_PB2_DIR}/skylane_pb2.py
        DESTINATION ${SKYLANE_PYTHON_INSTALL_DIR})
# The shipped maps go inside the package, so names like "aoba43" resolve without the sources.
install(DIRECTORY ${SKYLANE_MAPS_DIR}/ DESTINATION ${SKYLANE_PYTHON_INSTALL_DIR}/skylane/maps)
