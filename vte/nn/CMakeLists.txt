# nn: the libtorch building blocks every model and learner is made of (MLP,
# squashed Gaussian actor, twin critic, transformer, module archive, compute
# threads), and the torch precompiled header all torch targets share.

# Built once and reused (REUSE_FROM) by every TORCH target; it has the same
# usage requirements as they do (a PCH is only used when the defines and
# flags match, e.g. -pthread).
add_library(vte_torch_pch STATIC torch_pch.cc)
target_link_libraries(vte_torch_pch PUBLIC vte_env vte_util ${TORCH_LIBRARIES} Threads::Threads)
target_precompile_headers(vte_torch_pch PRIVATE <torch/torch.h>)

vte_add_library(vte_nn TORCH
  SOURCES compute_threads.cc mlp.cc squashed_gaussian_actor.cc twin_critic.cc
          module_archive.cc transformer.cc flat_adam.cc
          adam_kernel.cc fused_gru.cc linear_recurrence.cc
  DEPS vte_util)

# The Adam kernel vectorises only with -fno-math-errno (std::sqrt) and -O3;
# it includes no torch, so it skips the shared PCH (whose flags differ).
set_source_files_properties(adam_kernel.cc PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno" SKIP_PRECOMPILE_HEADERS ON)
