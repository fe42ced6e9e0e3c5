# skylane_replay: the replay file (skylane.replay.v1, JSON lines): its lines, writer, bounded
# reader, the check that replays a recording through the World, and the SVG renderer.
skylane_library(replay SOURCES replay.cpp replay_check.cpp replay_lines.cpp replay_reader.cpp
                               replay_svg.cpp replay_writer.cpp
                DEPS skylane_core skylane_drp skylane_lifelong skylane_paths PRIVATE_DEPS nlohmann_json::nlohmann_json)
