vte_add_binary(dist_worker TORCH SOURCES dist_worker.cc DEPS vte_dist)
vte_add_test(distributed_test TORCH SOURCES distributed_test.cc
  LIBS vte_dist LABELS integration TIMEOUT 300)
target_compile_definitions(distributed_test PRIVATE
  DIST_WORKER="$<TARGET_FILE:dist_worker>")
add_dependencies(distributed_test dist_worker)
vte_add_test(distributed_love_test TORCH SOURCES distributed_love_test.cc
  LIBS vte_models vte_dist LABELS integration)
