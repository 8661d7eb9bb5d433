# client: the typed VteService client, MuJoCo rollouts against the server
# and a closed-loop load generator (vte-client and the tests use them).
add_library(vte_client STATIC
  client/vte_client.cc
  client/embed_stream.cc
  client/rollout.cc
  client/load_generator.cc
)
target_link_libraries(vte_client PUBLIC vte_grpc_status vte_env vte_proto gRPC::grpc++
                      absl::time absl::str_format)
target_compile_options(vte_client PRIVATE ${VTE_WARNINGS})
