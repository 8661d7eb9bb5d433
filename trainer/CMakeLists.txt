add_executable(vte-trainer
  main.cc
  env_commands.cc
  dataset_commands.cc
  sac_commands.cc
  collect_commands.cc
  love_commands.cc
  vte_commands.cc
  gcpc_commands.cc
  pipeline_commands.cc
  eval_commands.cc
  iq_learn_commands.cc
  imitation_summary_commands.cc
  perturbation_commands.cc
  bc_policy_commands.cc
  beyond_commands.cc

)
target_include_directories(vte-trainer PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vte-trainer PRIVATE vte_nn vte_env vte_data vte_util)
target_compile_options(vte-trainer PRIVATE ${VTE_WARNINGS})
