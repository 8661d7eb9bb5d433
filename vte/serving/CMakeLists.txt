# serving: the model server's layers (repository, validation, worker pool,
# metrics, the gRPC service). Torch-free: bundles come in through a
# BundleLoader, so this library and its headers never see libtorch.
add_library(vte_grpc_status STATIC serving/grpc_status.cc)
target_include_directories(vte_grpc_status PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vte_grpc_status PUBLIC gRPC::grpc++ absl::status)
target_compile_options(vte_grpc_status PRIVATE ${VTE_WARNINGS})

add_library(vte_serving STATIC
  serving/log.cc
  serving/server_config.cc
  serving/metrics.cc
  serving/metrics_http_server.cc
  serving/model_repository.cc
  serving/request_validation.cc
  serving/inference_pool.cc
  serving/vte_service_impl.cc
  serving/stream_embed.cc
  serving/server.cc
)
target_link_libraries(vte_serving PUBLIC
  vte_grpc_status vte_util vte_proto vte_search gRPC::grpc++ gRPC::grpc++_reflection
  prometheus-cpp::core absl::flat_hash_map absl::time
  Threads::Threads)
target_compile_options(vte_serving PRIVATE ${VTE_WARNINGS})
