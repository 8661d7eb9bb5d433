# vte-client: calls a vte-server (rollouts, dataset embedding, admin, bench).
vte_add_binary(vte-client
  SOURCES main.cc common.cc rollout_command.cc dataset_commands.cc
          admin_commands.cc bench_command.cc search_command.cc
  DEPS vte_client vte_data vte_env vte_util)
