vte_add_test(perturbation_study_test TORCH SOURCES perturbation_study_test.cc LIBS vte_eval LABELS unit)
vte_add_test(bundle_evaluation_test TORCH SOURCES bundle_evaluation_test.cc
  LIBS vte_eval vte_bundle_fixture LABELS unit TIMEOUT 300)
vte_add_test(ood_sets_test TORCH SOURCES ood_sets_test.cc LIBS vte_eval LABELS unit)
