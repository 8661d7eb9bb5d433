# datagen: making datasets: picking level policies from a SAC run and
# collecting their episodes.
vte_add_library(vte_datagen TORCH
  SOURCES collection.cc level_targets.cc
  DEPS vte_rl vte_rollout vte_env vte_data vte_util)
