# vte-client as a process against a real server process (vte-server-test
# over the serving tests' test bundles, tests/serving): rollouts, the dataset
# commands, models, health and bench.
vte_add_test(client_end_to_end_test
  SOURCES client_end_to_end_test.cc
  LIBS vte_test_util vte_client vte_test_bundle vte_data vte_env vte_util
  LABELS integration TIMEOUT 600)
add_dependencies(client_end_to_end_test vte-server-test vte-client)

# The library behind the vte-client commands (vte/client/) against a real
# server process: demonstrations, rollout series, dataset CSVs, search
# requests and benchmarks.
vte_add_test(client_library_test
  SOURCES client_library_test.cc
  LIBS vte_test_util vte_client vte_test_bundle vte_data vte_env vte_util
  LABELS integration TIMEOUT 600)
add_dependencies(client_library_test vte-server-test)
