# The pure core: one static library per concept, no sockets, nothing from proto/, server/ or
# client/. Every library sees only its own headers and those of the libraries it links (its
# include root, see skylane_include_root in the top-level CMakeLists.txt), so an include of a
# library it does not link is a "file not found" build error.
#
#   core    types, graph, task, world, rules, rng, file_read  (standard library, POSIX)
#   maps    map files, DRP import, generator, scenarios       core, nlohmann_json
#   paths   shortest paths, path checker                      core
#   policy  policy interface, search module, plan replay,     core, paths
#           episode runner, policy-format registry
#   solver  CBS (constraints, conflicts, space-time A*),      core, paths, policy
#           joint A*, brute force, best response
#   learn   MLP and kernels, Adam, replay memory, DQN,        core, paths, policy, Eigen
#           encoder, frozen DQN policy, weights I/O
#   train   training environments, MARL-SA trainer,           core, paths, policy, learn
#           presets, episode CSV, greedy evaluation
#   replay  replay files: writer, bounded reader, check,      core, nlohmann_json
#           SVG renderer
#   env     N worlds on a thread pool (VectorEnv), the        core, paths, policy, learn
#           observation arrays a Python learner reads
function(skylane_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(lib skylane_${name})
  if(ARG_SOURCES)
    add_library(${lib} STATIC ${ARG_SOURCES})
    set(scope PUBLIC)
  else()
    add_library(${lib} INTERFACE)
    set(scope INTERFACE)
  endif()
  skylane_include_root(${lib} ${scope} common/${name})
  target_link_libraries(${lib} ${scope} ${ARG_DEPS})
  if(ARG_PRIVATE_DEPS)
    target_link_libraries(${lib} PRIVATE ${ARG_PRIVATE_DEPS})
  endif()
  add_library(skylane::${name} ALIAS ${lib})
endfunction()

add_subdirectory(core)
add_subdirectory(maps)
add_subdirectory(paths)
add_subdirectory(policy)
add_subdirectory(solver)
add_subdirectory(learn)
add_subdirectory(train)
add_subdirectory(replay)
add_subdirectory(env)
