# Benchmarks.

# env_bench: LocomotionEnv::Step versus a bare MuJoCo loop (bench/run.sh).
add_executable(env_bench env_bench.cc)
target_include_directories(env_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(env_bench PRIVATE vte_env vte_util)
target_compile_options(env_bench PRIVATE ${VTE_WARNINGS})

# sac_bench: SAC updates/s and FLOP rate against a plain matmul.
add_executable(sac_bench sac_bench.cc)
target_include_directories(sac_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(sac_bench PRIVATE vte_rl)
target_compile_options(sac_bench PRIVATE ${VTE_WARNINGS})
target_precompile_headers(sac_bench REUSE_FROM vte_torch_pch)

# love_bench: seconds per epoch of the LOVE skill extractor for a config.
add_executable(love_bench love_bench.cc)
target_include_directories(love_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(love_bench PRIVATE vte_models)
target_compile_options(love_bench PRIVATE ${VTE_WARNINGS})
target_precompile_headers(love_bench REUSE_FROM vte_torch_pch)

# vte_bench: seconds per step and per epoch of the VTE stage for a config.
add_executable(vte_bench vte_bench.cc)
target_include_directories(vte_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vte_bench PRIVATE vte_models)
target_compile_options(vte_bench PRIVATE ${VTE_WARNINGS})
target_precompile_headers(vte_bench REUSE_FROM vte_torch_pch)

# math_bench: exact t-SNE, PCA and W2 on report-sized embedding sets.
add_executable(math_bench math_bench.cc)
target_include_directories(math_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(math_bench PRIVATE vte_math)
target_compile_options(math_bench PRIVATE ${VTE_WARNINGS})

# iq_learn_bench: ms per conditional IQ-Learn update at the configs' sizes.
add_executable(iq_learn_bench iq_learn_bench.cc)
target_include_directories(iq_learn_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(iq_learn_bench PRIVATE vte_rl)
target_compile_options(iq_learn_bench PRIVATE ${VTE_WARNINGS})
target_precompile_headers(iq_learn_bench REUSE_FROM vte_torch_pch)

# echo_server: a bare vte.v1 Act/Embed gRPC server answering zeros at once,
# the floor serving_bench compares vte-server with.
add_executable(echo_server echo_server.cc)
target_include_directories(echo_server PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(echo_server PRIVATE vte_proto vte_util gRPC::grpc++)
target_compile_options(echo_server PRIVATE ${VTE_WARNINGS})

# serving_bench: Act / Embed latency and calls/s of vte-server (batching off
# and on) beside echo_server, each its own process, plus the in-process
# forward cost. Runs the real server, and vte-trainer untrained-bundle when
# no shipped bundle is there.
add_executable(serving_bench serving_bench.cc child_process.cc metrics_scrape.cc)
target_include_directories(serving_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(serving_bench PRIVATE vte_client vte_bundle vte_data vte_util)
target_compile_options(serving_bench PRIVATE ${VTE_WARNINGS})
target_compile_definitions(serving_bench PRIVATE
  VTE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}"
  VTE_SERVER_BINARY="$<TARGET_FILE:vte-server>"
  VTE_ECHO_SERVER_BINARY="$<TARGET_FILE:echo_server>"
  VTE_TRAINER_BINARY="$<TARGET_FILE:vte-trainer>")
add_dependencies(serving_bench echo_server vte-server vte-trainer)

# search_bench: exact against HNSW search (recall@k, query latency, build
# time) at the datasets' sizes and on a synthetic 1e6-entry index.
add_executable(search_bench search_bench.cc)
target_include_directories(search_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(search_bench PRIVATE vte_search vte_util)
target_compile_options(search_bench PRIVATE ${VTE_WARNINGS})

# stream_bench: StreamEmbed update latency as a trajectory grows, and the
# steps a held-out trajectory needs before its level reads right.
add_executable(stream_bench stream_bench.cc)
target_include_directories(stream_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stream_bench PRIVATE vte_bundle vte_data vte_util)
target_compile_options(stream_bench PRIVATE ${VTE_WARNINGS})
