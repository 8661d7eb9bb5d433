# rl: the learners: SAC (the data policies), conditional IQ-Learn and
# behaviour cloning, with the conditioning tables they read.
vte_add_library(vte_rl TORCH
  SOURCES sac.cc sac_training.cc iq_learn.cc iq_learn_training.cc
          off_policy_config.cc conditioning_table.cc bc_policy.cc
  DEPS vte_rollout vte_train vte_dist vte_nn vte_data vte_plot vte_env
       vte_util)
