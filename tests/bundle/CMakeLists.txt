# A trained-in-seconds bundle on a scripted dataset, shared by the bundle,
# exporter and evaluation tests.
vte_add_library(vte_bundle_fixture TORCH SOURCES bundle_fixture.cc DEPS vte_bundle GTest::gtest)
vte_add_test(bundle_test TORCH SOURCES bundle_test.cc LIBS vte_bundle vte_bundle_fixture LABELS unit TIMEOUT 300)
vte_add_test(trajectory_encoder_test TORCH SOURCES trajectory_encoder_test.cc
  LIBS vte_bundle vte_bundle_fixture LABELS unit TIMEOUT 300)
vte_add_test(iq_policy_export_test TORCH SOURCES iq_policy_export_test.cc
  LIBS vte_bundle vte_bundle_fixture LABELS unit TIMEOUT 300)
vte_add_test(bc_policy_export_test TORCH SOURCES bc_policy_export_test.cc
  LIBS vte_bundle vte_bundle_fixture LABELS unit TIMEOUT 300)
vte_add_test(shipped_models_test SOURCES shipped_models_test.cc LIBS vte_serving vte_bundle LABELS unit)
