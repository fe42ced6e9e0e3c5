# skylane-replay (check, render) and skylane-render: the same source, two names.
foreach(name skylane-replay skylane-render)
  add_executable(${name} main.cpp png_export.cpp)
  target_link_libraries(${name} PRIVATE skylane_replay CLI11::CLI11)
endforeach()
