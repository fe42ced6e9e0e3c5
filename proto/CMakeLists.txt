# skylane_proto: the C++ classes of proto/skylane.proto, core<->wire conversions, the swarm
# observations (minor 4), the
# length-prefix frame codec, and the Python
# module (build/python/skylane_pb2.py) for client/python.
protobuf_generate_cpp(SKYLANE_PROTO_SRCS SKYLANE_PROTO_HDRS skylane.proto)
add_library(skylane_proto STATIC ${SKYLANE_PROTO_SRCS} ${SKYLANE_PROTO_HDRS} wire.cpp messages.cpp frame_codec.cpp swarm.cpp)
# Generated headers are included as "skylane.pb.h"; helpers as "proto/wire.h".
target_include_directories(skylane_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
skylane_include_root(skylane_proto PUBLIC proto)
target_link_libraries(skylane_proto PUBLIC skylane_core skylane_drp skylane_lifelong protobuf::libprotobuf)

# Python bindings for client/python, generated at build time (nothing generated is checked in).
set(SKYLANE_PYTHON_OUT ${CMAKE_BINARY_DIR}/python)
add_custom_command(
  OUTPUT ${SKYLANE_PYTHON_OUT}/skylane_pb2.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SKYLANE_PYTHON_OUT}
  COMMAND protobuf::protoc --python_out=${SKYLANE_PYTHON_OUT} -I ${CMAKE_CURRENT_SOURCE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/skylane.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/skylane.proto
  COMMENT "Generating Python protobuf module skylane_pb2.py")
add_custom_target(skylane_proto_python ALL DEPENDS ${SKYLANE_PYTHON_OUT}/skylane_pb2.py)
set(SKYLANE_PYTHON_PB2_DIR ${SKYLANE_PYTHON_OUT} CACHE INTERNAL "where skylane_pb2.py is generated")
