# Shared test support: the StatusIs / IsOk matchers (header-only), a real
# server process launcher with its HTTP scrape, and a scripted dataset.
# ServerProcess::Start and ClientBinary() run vte-server-test and vte-client:
# a test that calls them adds those targets as dependencies.
vte_add_library(vte_test_util SOURCES server_process.cc
  DEPS vte_client vte_util GTest::gtest GTest::gmock)
target_compile_definitions(vte_test_util PRIVATE
  VTE_TEST_SERVER_BINARY="$<TARGET_FILE:vte-server-test>"
  VTE_CLIENT_BINARY="$<TARGET_FILE:vte-client>")
