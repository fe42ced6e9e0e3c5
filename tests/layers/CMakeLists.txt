# The library layers: every include names the library itself or one it links (the build refuses
# most wrong includes already; this also covers headers no source of the library includes), and
# docs/layers.svg is the picture of today's CMake files.
add_test(NAME library_layers
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/layers/layers.py check ${CMAKE_SOURCE_DIR})
add_test(NAME library_layers_picture_is_current
         COMMAND bash -c "/usr/bin/python3 '${CMAKE_SOURCE_DIR}/tools/layers/layers.py' svg '${CMAKE_SOURCE_DIR}' '${CMAKE_CURRENT_BINARY_DIR}/layers.svg' && cmp '${CMAKE_CURRENT_BINARY_DIR}/layers.svg' '${CMAKE_SOURCE_DIR}/docs/layers.svg' || { echo 'docs/layers.svg is stale: run tools/layers/layers.py svg . docs/layers.svg'; exit 1; }")
