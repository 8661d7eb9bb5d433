# The serving tests. Until vte::Bundle::Load lands, a tiny torch-backed
# bundle (test_bundle.*) stands in for trained models.
add_library(vte_test_bundle STATIC test_bundle.cc)
target_include_directories(vte_test_bundle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vte_test_bundle PUBLIC vte_util vte_proto absl::statusor
                      PRIVATE ${TORCH_LIBRARIES})
target_compile_options(vte_test_bundle PRIVATE ${VTE_WARNINGS})
target_precompile_headers(vte_test_bundle REUSE_FROM vte_torch_pch)

vte_add_test(serving_test
  SOURCES log_test.cc server_config_test.cc request_validation_test.cc
          inference_pool_test.cc metrics_test.cc
  LIBS vte_serving LABELS unit)
# (vte_add_test's ENVIRONMENT list loses VTE_SOURCE_DIR, so pass it in)
target_compile_definitions(serving_test PRIVATE VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
vte_add_test(model_repository_test SOURCES model_repository_test.cc
  LIBS vte_serving vte_test_bundle LABELS unit)
