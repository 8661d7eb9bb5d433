# vte-trainer: every offline stage (SAC, datasets, LOVE, VTE, baselines,
# heads, policies, evaluation), one subcommand each, the untrained
# bundles the deploy tests and benchmarks serve, and the committed training
# milestones.
vte_add_binary(vte-trainer TORCH
  SOURCES main.cc common.cc env_commands.cc dataset_commands.cc
          sac_commands.cc collect_commands.cc love_commands.cc
          vte_commands.cc gcpc_commands.cc pipeline_commands.cc
          eval_commands.cc iq_learn_commands.cc imitation_summary_commands.cc
          perturbation_commands.cc bc_policy_commands.cc
          search_index_commands.cc ood_commands.cc
          untrained_bundle_commands.cc milestone_commands.cc
          stage_summaries.cc import_commands.cc
  DEPS vte_eval vte_datagen vte_report vte_bundle vte_models vte_rl
       vte_train vte_servable vte_plot vte_env vte_data vte_util)
