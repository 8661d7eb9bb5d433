vte_add_test(mlp_test TORCH SOURCES mlp_test.cc LIBS vte_nn LABELS unit)
vte_add_test(module_archive_test TORCH SOURCES module_archive_test.cc LIBS vte_rl LABELS unit)
vte_add_test(squashed_gaussian_actor_test TORCH SOURCES squashed_gaussian_actor_test.cc LIBS vte_nn LABELS unit)
vte_add_test(flat_adam_test TORCH SOURCES flat_adam_test.cc LIBS vte_nn LABELS unit)
