# The pure core: one static library per concept, no sockets, nothing from proto/, server/ or
# client/. Every library sees only its own headers and those of the libraries it links (its
# include root, see skylane_include_root in the top-level CMakeLists.txt), so an include of a
# library it does not link is a "file not found" build error. The last column is what each
# links, as its skylane_library(...) call in common/NAME/CMakeLists.txt says (private in
# brackets):
#
#   core    types, graph, task, world (a facade over a rule    standard library, POSIX
#           set), skylane rules, rng, file_read, CPU clock,
#           median/percentile
#   maps    map files, CSV map import, generator, scenarios    core (nlohmann_json)
#   paths   shortest paths, remaining cost, path checker       core
#   drp     DRP episode and rule set, Python rounding, DRP     core, maps
#           map, DRP planner, space-time search, optimal
#           solver
#   lifelong orders (stream, file), assignment rules, the     core, paths (nlohmann_json)
#           lifelong mode of skylane's rule set
#   policy  policy interface, search module (both rules),      core, paths
#           plan replay, decision-time rollout around any
#           policy (RolloutPolicy), episode runner, policy-
#           format registry
#   solver  CBS (constraints, conflicts, space-time A*),       core, paths, policy
#           joint A*, brute force, best response, fleet
#           planner (SIPP, LNS), focal CBS, optimum comparison
#   features the encoder τ as a sparse vector (what a          core, paths, policy
#           learning drone observes, without the network)
#   learn   MLP and kernels, Adam, replay memory, sum tree,    core, paths, policy,
#           DQN, frozen DQN policy and its shield's            features, Eigen
#           simulation, weights metadata and files, policy     (lifelong, nlohmann_json)
#           formats, lifelong learned drones and their shield
#   train   training environments, MARL-SA trainer, methods,   core, paths, policy, learn,
#           presets, episode CSV, greedy evaluation            solver, Threads
#   replay  replay files: writer, bounded reader, check,       core, drp, lifelong, paths
#           SVG renderer (lifelong episodes too)              (nlohmann_json)
#   env     N worlds on a thread pool (VectorEnv), the         core, paths, policy,
#           observation arrays a Python learner reads          features, Threads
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
add_subdirectory(drp)
add_subdirectory(lifelong)
add_subdirectory(policy)
add_subdirectory(features)
add_subdirectory(solver)
add_subdirectory(learn)
add_subdirectory(train)
add_subdirectory(replay)
add_subdirectory(env)
