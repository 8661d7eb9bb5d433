# bundle: the libtorch servable behind vte::Bundle (vte/serving/servable.h),
# loaded by LoadBundle with one trajectory encoder per manifest kind
# (trajectory_encoder), and the exporters that publish version folders
# (export/: bundle, the pipeline's bundle, cloned policy, IQ-Learn policy,
# search index, untrained bundle).
vte_add_library(vte_bundle TORCH
  SOURCES torch_bundle.cc trajectory_encoder.cc saved_weight_dims.cc
          bundle_policy.cc policy_conditioning.cc
          dataset_embedding.cc
          export/bundle_export.cc export/pipeline_bundle.cc
          export/bc_policy_export.cc export/iq_policy_export.cc
          export/search_index_export.cc export/untrained_bundle_export.cc
  DEPS vte_servable vte_models vte_rl vte_rollout vte_search vte_train
       vte_nn vte_env vte_data vte_util)
