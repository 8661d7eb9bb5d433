# Shared test support: the StatusIs / IsOk matchers (header-only), a real
# server process launcher with its HTTP scrape, and a scripted dataset.
vte_add_library(vte_test_util SOURCES server_process.cc
  DEPS vte_client vte_util GTest::gtest GTest::gmock)
# The launcher starts the test server and the client that tests/serving
# builds; only the paths are needed here, so no build dependency.
target_compile_definitions(vte_test_util PRIVATE
  VTE_TEST_SERVER_BINARY="$<TARGET_FILE:vte-server-test>"
  VTE_CLIENT_BINARY="$<TARGET_FILE:vte-client>")
