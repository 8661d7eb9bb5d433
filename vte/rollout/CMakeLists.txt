# rollout: whole episodes of a policy in MuJoCo, batched across environments,
# and the metrics on them (imitation error, validation score) that both the
# online learners and the evaluation use.
vte_add_library(vte_rollout TORCH
  SOURCES policy_evaluation.cc imitation_evaluation.cc validation_score.cc
  DEPS vte_train vte_nn vte_env vte_util)
