# serving: the model server's layers (repository, validation, worker pool,
# metrics, the gRPC service). Torch-free: bundles come in through a
# BundleLoader, so this library and its headers never see libtorch.

# The servable interface (servable.h) and the OOD scoring through it: the
# torch-free contract the torch bundle implements and that the evaluation
# and the server call, as TF Serving's core/ knows no platform.
vte_add_library(vte_servable SOURCES ood_score.cc DEPS vte_math vte_proto vte_util)

vte_add_library(vte_grpc_status SOURCES grpc_status.cc DEPS gRPC::grpc++ absl::status)

# /metrics is served by libmicrohttpd (metrics_http_server.h says why not
# prometheus-cpp's civetweb exposer).
find_package(PkgConfig REQUIRED)
pkg_check_modules(MICROHTTPD REQUIRED IMPORTED_TARGET GLOBAL libmicrohttpd)

# Reading and checking PEM certificate and key files (OpenSSL), for the
# server's tls block and vte-client's --tls_* flags.
vte_add_library(vte_tls_files SOURCES tls_files.cc
  DEPS vte_util absl::status absl::statusor absl::time
  PRIVATE_DEPS OpenSSL::Crypto)

vte_add_library(vte_serving
  SOURCES clock.cc log.cc rpc.cc server_config.cc metrics.cc
          metrics_http_server.cc model_repository.cc request_validation.cc
          inference_pool.cc vte_service_impl.cc inference_tasks.cc
          stream_embed.cc tls_certificate_reloader.cc server_credentials.cc
          admin_authorization.cc server.cc
  DEPS vte_servable vte_grpc_status vte_tls_files vte_search vte_util
       vte_proto gRPC::grpc++ gRPC::grpc++_reflection prometheus-cpp::core
       absl::flat_hash_map absl::synchronization absl::time Threads::Threads
  PRIVATE_DEPS PkgConfig::MICROHTTPD)
