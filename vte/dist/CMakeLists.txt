# dist: data-parallel training on torch.distributed's C++ engine (c10d): the
# rendezvous and Gloo process group of a run's ranks, and DDP-style gradient
# averaging for one module.
vte_add_library(vte_dist TORCH
  SOURCES distributed_options.cc process_group.cc data_parallel.cc
          all_reduce_with_grad.cc
  DEPS vte_util gloo)
