# Benchmarks (bench/run.sh runs them): each prints its figure beside the
# limit or peer it is judged against, in one run.

# the training benchmarks' synthetic dataset of the paper's size
vte_add_library(vte_bench_data SOURCES synthetic_dataset.cc
  DEPS vte_data vte_env vte_util)

# env_bench: LocomotionEnv::Step versus a bare MuJoCo loop.
vte_add_binary(env_bench SOURCES env_bench.cc DEPS vte_env vte_util)
# sac_bench: SAC updates/s and FLOP rate against a plain matmul.
vte_add_binary(sac_bench TORCH SOURCES sac_bench.cc python_peer.cc
  DEPS vte_rl vte_util)
target_compile_definitions(sac_bench PRIVATE VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
# love_bench: seconds per epoch of the LOVE skill extractor for a config.
vte_add_binary(love_bench TORCH SOURCES love_bench.cc
  DEPS vte_models vte_bench_data)
# vte_bench: seconds per step and per epoch of the VTE stage for a config.
vte_add_binary(vte_bench TORCH SOURCES vte_bench.cc
  DEPS vte_models vte_bench_data)
# math_bench: exact t-SNE, PCA and W2 on report-sized embedding sets.
vte_add_binary(math_bench SOURCES math_bench.cc DEPS vte_math)
# iq_learn_bench: ms per conditional IQ-Learn update at the configs' sizes.
vte_add_binary(iq_learn_bench TORCH SOURCES iq_learn_bench.cc python_peer.cc
  DEPS vte_rl vte_util)
target_compile_definitions(iq_learn_bench PRIVATE VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
# echo_server: a bare vte.v1 Act/Embed gRPC server answering zeros at once,
# the floor serving_bench compares vte-server with.
vte_add_binary(echo_server SOURCES echo_server.cc
  DEPS vte_proto vte_util gRPC::grpc++)
# search_bench: exact against HNSW search (recall@k, query latency, build
# time) at the datasets' sizes and on a synthetic 1e6-entry index.
vte_add_binary(search_bench SOURCES search_bench.cc DEPS vte_search vte_util)
# stream_bench: StreamEmbed update latency as a trajectory grows, and the
# steps a held-out trajectory needs before its level reads right.
vte_add_binary(stream_bench SOURCES stream_bench.cc
  DEPS vte_bundle vte_data vte_util)

# serving_bench: Act / Embed latency and calls/s of vte-server (batching off
# and on) beside echo_server, each its own process, plus the in-process
# forward cost. Runs the real server, and vte-trainer untrained-bundle when
# no shipped bundle is there.
vte_add_binary(serving_bench SOURCES serving_bench.cc metrics_scrape.cc
  DEPS vte_client vte_bundle vte_data vte_util)
target_compile_definitions(serving_bench PRIVATE
  VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  VTE_SERVER_BINARY="$<TARGET_FILE:vte-server>"
  VTE_ECHO_SERVER_BINARY="$<TARGET_FILE:echo_server>"
  VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(serving_bench echo_server vte-server vte-trainer)
# ddp_bench: data-parallel VTE steps, 1 rank against 2, and the speed-up.
vte_add_binary(ddp_bench TORCH SOURCES ddp_bench.cc DEPS vte_models vte_dist)
# embed_bench: Embed of each shipped VTE bundle, batched and single, beside
# the sgemm limit of its dominant layer.
vte_add_binary(embed_bench TORCH SOURCES embed_bench.cc DEPS vte_bundle vte_util)
target_compile_definitions(embed_bench PRIVATE VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
