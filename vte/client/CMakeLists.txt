# client: the typed VteService client, MuJoCo rollouts against the server,
# a closed-loop load generator, and the library behind each vte-client
# command (demonstrations and rollout series, dataset inference to CSV,
# trajectory search, benchmarks); vte-client and the tests use them.
vte_add_library(vte_client
  SOURCES vte_client.cc embed_stream.cc rollout.cc load_generator.cc
          dataset_trajectories.cc demonstration.cc rollout_series.cc
          rollout_report.cc episode_outputs.cc dataset_csv.cc benchmark.cc
          trajectory_search.cc
  DEPS vte_grpc_status vte_tls_files vte_env vte_data vte_util vte_proto
       gRPC::grpc++ absl::time absl::str_format)
