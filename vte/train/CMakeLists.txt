# train: what every training run is made of: checkpoint folders, the state of
# an online run, the loop of an offline run with its early-stopping monitor
# set, the replay buffer, observation standardization, the file
# references a run's outputs are recorded by, and the store of the
# milestones committed to the tree.
vte_add_library(vte_train TORCH
  SOURCES checkpoint_folder.cc online_run_state.cc epoch_loop.cc
          monitor_set.cc replay_buffer.cc obs_standardizer.cc file_ref.cc
          milestone_store.cc
  DEPS vte_dist vte_nn vte_plot vte_env vte_util vte_proto)
