# models: the representation models and their training: LOVE, VTE (and
# VTE-MLP), GCPC / GCPC-NR and the downstream heads, and the pipeline's
# stages on files (pipeline_stages.h).
vte_add_library(vte_models TORCH
  SOURCES trajectory_batch.cc training_statistics.cc love.cc love_training.cc
          vte.cc vte_training.cc gcpc.cc gcpc_training.cc heads.cc
          heads_split.cc heads_training.cc task_action_box.cc
          training_provenance.cc pipeline_stages.cc
  DEPS vte_rl vte_train vte_dist vte_nn vte_math vte_plot vte_data vte_env
       vte_util)
