# The core library, one folder and one target per subsystem, added in layer
# order (docs/architecture.md): each layer uses only those before it.
#   util -> env, data, math, plot -> nn -> dist -> train, search, rollout -> rl
#   -> models -> bundle -> eval, datagen, report -> serving, client
# Only the torch layers (nn and above, but not serving or client) see
# libtorch; they share one precompiled header (vte/nn/CMakeLists.txt).
add_subdirectory(util)
add_subdirectory(env)
add_subdirectory(data)
add_subdirectory(math)
add_subdirectory(plot)
add_subdirectory(nn)
add_subdirectory(dist)
add_subdirectory(train)
add_subdirectory(search)
add_subdirectory(rollout)
add_subdirectory(rl)
add_subdirectory(models)
add_subdirectory(bundle)
add_subdirectory(eval)
add_subdirectory(datagen)
add_subdirectory(report)
add_subdirectory(serving)
add_subdirectory(client)
