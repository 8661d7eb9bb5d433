# The core library, one target per subsystem. Only the nn-based subsystems see
# libtorch, and they share one precompiled header for it (compiling
# <torch/torch.h> costs ~14 s and 1.1 GB per file otherwise).

# Provenance: the commit the binaries were configured from.
execute_process(COMMAND git describe --always --dirty
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE VTE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT VTE_GIT_COMMIT)
  set(VTE_GIT_COMMIT unknown)
endif()
configure_file(util/build_info.cc.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc @ONLY)

add_library(vte_util STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc
  util/cli.cc
  util/file_util.cc
  util/version_folders.cc
  util/progress.cc
  util/csv_writer.cc
  util/plot.cc
  util/malloc_tuning.cc
  util/report_section.cc
)
target_include_directories(vte_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vte_util PUBLIC absl::status absl::statusor absl::strings
                      absl::str_format absl::span absl::time vte_proto)
target_compile_options(vte_util PRIVATE ${VTE_WARNINGS})

# env: MuJoCo tasks; the MJCF files are compiled into the library.
set(VTE_ASSETS
  ${CMAKE_CURRENT_SOURCE_DIR}/env/assets/hopper.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/env/assets/walker2d.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/env/assets/half_cheetah.xml
)
set(VTE_ASSETS_CC ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cc)
add_custom_command(
  OUTPUT ${VTE_ASSETS_CC}
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${VTE_ASSETS}" -DOUTPUT=${VTE_ASSETS_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/env/embed_assets.cmake
  DEPENDS ${VTE_ASSETS} ${CMAKE_CURRENT_SOURCE_DIR}/env/embed_assets.cmake
  COMMENT "Embedding MJCF models"
  VERBATIM)
add_library(vte_env STATIC
  env/mujoco_model.cc
  env/locomotion_env.cc
  env/hopper.cc
  env/walker2d.cc
  env/half_cheetah.cc
  env/tasks.cc
  env/vector_env.cc
  env/perturbed_env.cc
  ${VTE_ASSETS_CC}
)
target_link_libraries(vte_env PUBLIC vte_util mujoco::mujoco)
target_compile_options(vte_env PRIVATE ${VTE_WARNINGS})

# data: HDF5 trajectory datasets.
include(data/CMakeLists.txt OPTIONAL)

# serving: the model server (torch-free).
include(serving/CMakeLists.txt)
# client: the vte-client library.
include(client/CMakeLists.txt)

# math: torch-free numerics (K-Means, Hungarian assignment, t-SNE, PCA,
# Wasserstein distances).
add_library(vte_math STATIC
  math/clustering.cc
  math/point_set.cc
  math/tsne.cc
  math/pca.cc
  math/wasserstein.cc
)
target_link_libraries(vte_math PUBLIC vte_util)
target_compile_options(vte_math PRIVATE ${VTE_WARNINGS})

# search: torch-free neighbour search (exact, HNSW via Debian's header-only
# hnswlib) and the out-of-distribution scores, shared by the server, the
# bundles and the trainer.
add_library(vte_search STATIC
  search/exact_search.cc
  search/hnsw_search.cc
  search/search_index.cc
  search/ood_score.cc
)
target_link_libraries(vte_search PUBLIC vte_math vte_util vte_proto
                      absl::status absl::statusor absl::span Threads::Threads)
target_compile_options(vte_search PRIVATE ${VTE_WARNINGS})

# The torch precompiled header, built once and reused by every torch target.
add_library(vte_torch_pch STATIC util/torch_pch.cc)
# Same usage requirements as the targets that reuse it (a PCH is only used
# when the defines and flags match, e.g. -pthread).
target_link_libraries(vte_torch_pch PUBLIC vte_env vte_util ${TORCH_LIBRARIES} Threads::Threads)
target_precompile_headers(vte_torch_pch PRIVATE <torch/torch.h>)

# rl: SAC, conditional IQ-Learn, data collection and the shared RL pieces
# (MLP, actor, critics, replay buffer, checkpoint folders).
add_library(vte_rl STATIC
  util/compute_threads.cc
  rl/mlp.cc
  rl/squashed_gaussian_actor.cc
  rl/twin_critic.cc
  rl/replay_buffer.cc
  rl/checkpoint_folder.cc
  rl/online_run_state.cc
  rl/module_archive.cc
  rl/sac.cc
  rl/sac_training.cc
  rl/iq_learn.cc
  rl/iq_learn_training.cc
  rl/iq_actor_selection.cc
  rl/conditioning_table.cc
  rl/imitation_evaluation.cc
  rl/imitation_summary.cc
  rl/policy_evaluation.cc
  rl/bc_policy.cc
  rl/obs_standardizer.cc
  rl/validation_score.cc
  rl/perturbation_study.cc
  rl/collection.cc
)
target_link_libraries(vte_rl PUBLIC vte_env vte_data vte_util ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
target_compile_options(vte_rl PRIVATE ${VTE_WARNINGS})
target_precompile_headers(vte_rl REUSE_FROM vte_torch_pch)

# nn: the libtorch representation models (models/): LOVE, VTE, heads, bundle.
set(VTE_NN_SOURCES
  models/file_ref.cc
  models/trajectory_batch.cc
  models/training_statistics.cc
  models/love.cc
  models/love_training.cc
  models/transformer.cc
  models/vte.cc
  models/vte_training.cc
  models/gcpc.cc
  models/gcpc_training.cc
  models/heads.cc
  models/heads_split.cc
  models/heads_training.cc
  models/bundle.cc
  models/bundle_export.cc
  models/bundle_evaluation.cc
  models/bundle_policy.cc
  models/bc_policy_export.cc
  models/policy_conditioning.cc
  models/iq_policy_export.cc
  models/ood_evaluation.cc
  models/search_index_export.cc
)
add_library(vte_nn STATIC ${VTE_NN_SOURCES})
target_link_libraries(vte_nn PUBLIC vte_rl vte_env vte_data vte_util ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
target_compile_options(vte_nn PRIVATE ${VTE_WARNINGS})
target_precompile_headers(vte_nn REUSE_FROM vte_torch_pch)
target_link_libraries(vte_nn PUBLIC vte_math vte_search)
