# The serving tests. A tiny torch-backed bundle (test_bundle.*) with known
# outputs serves the unit and end-to-end tests; the real vte-server and
# vte::LoadBundle are exercised by request_fuzz_test and
# search_ood_streaming_test.
add_library(vte_test_bundle STATIC test_bundle.cc)
target_include_directories(vte_test_bundle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vte_test_bundle PUBLIC vte_util vte_proto absl::statusor
                      PRIVATE ${TORCH_LIBRARIES})
target_compile_options(vte_test_bundle PRIVATE ${VTE_WARNINGS})
target_precompile_headers(vte_test_bundle REUSE_FROM vte_torch_pch)

# (test_certificates.cc runs the openssl command through vte_test_util)
vte_add_test(serving_test
  SOURCES log_test.cc server_config_test.cc request_validation_test.cc
          inference_pool_test.cc metrics_test.cc metrics_http_server_test.cc
          admin_authorization_test.cc tls_certificate_reloader_test.cc
          metrics_tls_test.cc test_certificates.cc
  LIBS vte_serving vte_test_util LABELS unit)
# (vte_add_test's ENVIRONMENT list loses VTE_SOURCE_DIR, so pass it in)
target_compile_definitions(serving_test PRIVATE VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
vte_add_test(ood_score_test SOURCES ood_score_test.cc LIBS vte_servable LABELS unit)
# (vte_bundle: the real LoadBundle over tests/testdata/models)
vte_add_test(model_repository_test SOURCES model_repository_test.cc
  LIBS vte_serving vte_test_bundle vte_bundle LABELS unit)

# The real vte-server program over test bundles, for the end-to-end tests.
add_executable(vte-server-test test_server_main.cc)
target_include_directories(vte-server-test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vte-server-test PRIVATE vte_serving vte_test_bundle ${TORCH_LIBRARIES})
target_compile_options(vte-server-test PRIVATE ${VTE_WARNINGS})
target_precompile_headers(vte-server-test REUSE_FROM vte_torch_pch)

# Real server processes on loopback ports, real clients (C++ and Python;
# the vte-client binary's own tests are in tests/client).
vte_add_test(serving_integration_test
  SOURCES server_end_to_end_test.cc server_lifecycle_test.cc
  LIBS vte_test_util vte_client vte_test_bundle vte_data vte_env vte_util
  LABELS integration TIMEOUT 600)
target_compile_definitions(serving_integration_test PRIVATE
  VTE_TEST_SERVER_BINARY="$<TARGET_FILE:vte-server-test>"
  VTE_CLIENT_BINARY="$<TARGET_FILE:vte-client>"
  VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
add_dependencies(serving_integration_test vte-server-test vte-client)

# TLS, mutual TLS, certificate rotation and who may call ReloadModels,
# against the real server program, with certificates the openssl command
# makes at test time.
vte_add_test(tls_test
  SOURCES tls_test.cc test_certificates.cc
  LIBS vte_test_util vte_client vte_test_bundle vte_util
  LABELS integration TIMEOUT 600)
add_dependencies(tls_test vte-server-test vte-client)

# Seeded fuzzing of the request path against the real vte-server on an
# untrained bundle (vte-trainer untrained-bundle).
vte_add_test(request_fuzz_test
    SOURCES request_fuzz_test.cc
    LIBS vte_test_util vte_client vte_serving vte_test_bundle vte_bundle vte_util
    LABELS integration TIMEOUT 600)
  target_compile_definitions(request_fuzz_test PRIVATE
    VTE_TEST_SERVER_BINARY="$<TARGET_FILE:vte-server-test>"
    VTE_CLIENT_BINARY="$<TARGET_FILE:vte-client>"
    VTE_SERVER_BINARY="$<TARGET_FILE:vte-server>"
    VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
  add_dependencies(request_fuzz_test vte-server vte-trainer)

# Search, the OOD score and StreamEmbed against the real vte-server on a tiny
# bundle that the real vte-trainer trains, indexes and calibrates.
vte_add_test(search_ood_streaming_test
    SOURCES search_ood_streaming_test.cc
    LIBS vte_test_util vte_client vte_data vte_env vte_util
    LABELS integration TIMEOUT 900)
  target_compile_definitions(search_ood_streaming_test PRIVATE
    VTE_SERVER_BINARY="$<TARGET_FILE:vte-server>"
    VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>"
    VTE_CLIENT_BINARY="$<TARGET_FILE:vte-client>"
    VTE_TEST_SERVER_BINARY="$<TARGET_FILE:vte-server-test>")
  add_dependencies(search_ood_streaming_test vte-server vte-trainer vte-client)
