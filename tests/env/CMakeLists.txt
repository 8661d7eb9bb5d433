# Golden data of the reference models (tests/testdata/env/) and the program
# that writes it.
vte_add_library(vte_env_golden_data SOURCES golden_data.cc DEPS vte_env vte_util)
vte_add_binary(env_golden_writer SOURCES golden_writer_main.cc
  DEPS vte_env_golden_data vte_env vte_util)

vte_add_test(env_conformance_test SOURCES conformance_test.cc
  LIBS vte_env_golden_data vte_env vte_util LABELS unit)
vte_add_test(env_test
  SOURCES env_test.cc pusher_test.cc humanoid_standup_test.cc
  LIBS vte_env LABELS unit)
