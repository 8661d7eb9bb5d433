# eval: evaluation through exported bundles, as served: classification,
# regression, embedding maps and distances, OOD detection and its episode
# sets, the perturbation study and the choice of an IQ-Learn actor.
vte_add_library(vte_eval TORCH
  SOURCES bundle_evaluation.cc heads_rows.cc imitation_subject.cc
          ood_evaluation.cc ood_sets.cc
          perturbation_study.cc iq_actor_selection.cc
  DEPS vte_bundle vte_servable vte_models vte_datagen vte_rl vte_rollout
       vte_math vte_data vte_env vte_util)
