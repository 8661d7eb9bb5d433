# Shared test support: the StatusIs / IsOk matchers (header-only), a real
# server process launcher with its HTTP scrape, and a scripted dataset.
vte_add_library(vte_test_util SOURCES server_process.cc
  DEPS vte_client vte_util GTest::gtest GTest::gmock)
