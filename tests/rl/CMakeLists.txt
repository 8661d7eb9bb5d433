vte_add_test(sac_test SOURCES sac_test.cc LIBS vte_nn LABELS unit TIMEOUT 600)
vte_add_test(sac_learning_test SOURCES sac_learning_test.cc LIBS vte_nn LABELS slow TIMEOUT 900)
target_precompile_headers(sac_test REUSE_FROM vte_torch_pch)
target_precompile_headers(sac_learning_test REUSE_FROM vte_torch_pch)
