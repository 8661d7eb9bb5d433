vte_add_test(sac_test TORCH SOURCES sac_test.cc LIBS vte_rl LABELS unit TIMEOUT 600)
vte_add_test(sac_learning_test TORCH SOURCES sac_learning_test.cc LIBS vte_rl LABELS slow TIMEOUT 900)
vte_add_test(iq_learn_test TORCH SOURCES iq_learn_test.cc LIBS vte_eval LABELS unit TIMEOUT 600)
