# vte-client: calls a vte-server (rollouts, dataset embedding, admin, bench).
add_executable(vte-client
  main.cc
  common.cc
  rollout_command.cc
  dataset_commands.cc
  admin_commands.cc
  bench_command.cc
  search_command.cc
)
target_include_directories(vte-client PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vte-client PRIVATE vte_client vte_data vte_env vte_util)
target_compile_options(vte-client PRIVATE ${VTE_WARNINGS})
