# skylane_maps: the map and scenario files, the DRP importer and layout, the map generator.
skylane_library(maps SOURCES json_input.cpp map_file.cpp map_generator.cpp
                             map_import.cpp scenario.cpp
                DEPS skylane_core PRIVATE_DEPS nlohmann_json::nlohmann_json)
# Where the shipped maps live (tools and tests find them through this, never through the cwd).
target_compile_definitions(skylane_maps PUBLIC SKYLANE_MAPS_DIR="${SKYLANE_MAPS_DIR}")
# Three sources per translation unit: each parses nlohmann/json (129 -> 61 s of CPU sanitized).
set_target_properties(skylane_maps PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 3)
