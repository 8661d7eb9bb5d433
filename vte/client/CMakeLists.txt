# client: the typed VteService client, MuJoCo rollouts against the server
# and a closed-loop load generator (vte-client and the tests use them).
vte_add_library(vte_client
  SOURCES vte_client.cc embed_stream.cc rollout.cc load_generator.cc
  DEPS vte_grpc_status vte_tls_files vte_env vte_proto gRPC::grpc++ absl::time absl::str_format)
