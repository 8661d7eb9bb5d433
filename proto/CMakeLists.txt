# All .proto files build once into vte_proto, which every program links.
set(VTE_PROTOS
  vte/v1/checkpoint.proto
  vte/v1/policy_manifest.proto
  vte/v1/off_policy_config.proto
  vte/v1/sac_config.proto
  vte/v1/pipeline_config.proto
  vte/v1/gcpc_config.proto
  vte/v1/model_manifest.proto
  vte/v1/model_repository_config.proto
  vte/v1/iq_learn_config.proto
  vte/v1/paper_numbers.proto
  vte/v1/server_config.proto
  vte/v1/vte_service.proto
  grpc/health/v1/health.proto
)
add_library(vte_proto STATIC)
target_sources(vte_proto PRIVATE ${VTE_PROTOS})
target_include_directories(vte_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(vte_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

protobuf_generate(TARGET vte_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

# gRPC stubs (.grpc.pb.*) for the protos that declare services.
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
protobuf_generate(LANGUAGE grpc OUT_VAR VTE_GRPC_SOURCES
  PROTOS vte/v1/vte_service.proto grpc/health/v1/health.proto
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=${GRPC_CPP_PLUGIN}"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_sources(vte_proto PRIVATE ${VTE_GRPC_SOURCES})
