vte_add_test(env_conformance_test SOURCES conformance_test.cc LIBS vte_env LABELS unit)
vte_add_test(env_test SOURCES env_test.cc LIBS vte_env LABELS unit)
