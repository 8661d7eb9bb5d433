vte_add_test(obs_standardizer_test TORCH SOURCES obs_standardizer_test.cc LIBS vte_train LABELS unit)
vte_add_test(online_run_state_test TORCH SOURCES online_run_state_test.cc LIBS vte_rl LABELS unit)
vte_add_test(epoch_loop_test TORCH SOURCES epoch_loop_test.cc LIBS vte_train LABELS unit)
vte_add_test(monitor_set_test TORCH SOURCES monitor_set_test.cc LIBS vte_train LABELS unit)
