// A sum over the ranks that autograd can differentiate, for statistics that
// a data-parallel model takes over the whole global batch (BatchNorm's mean
// and variance, a marginal over every row), as PyTorch's SyncBatchNorm does
// with its all-reduce. Forward: y = sum over the ranks of x. Backward: each
// rank's dL/dx is the sum over the ranks of their dL/dy, so every rank's
// loss that reads y sends gradient to every rank's x.
//
// Every rank must call it at the same point of the same graph (the
// collectives of a group run in call order). At world size 1 (or without a
// group) it returns x itself.
//
// Threading: the training thread, like every collective of the group.
// Errors: a failed collective (forward or backward) throws
// std::runtime_error with the group's message naming the ranks that
// stopped; autograd passes a backward one on to the caller of backward().
#ifndef VTE_DIST_ALL_REDUCE_WITH_GRAD_H_
#define VTE_DIST_ALL_REDUCE_WITH_GRAD_H_

#include <ATen/core/Tensor.h>

#include <functional>

#include "vte/dist/process_group.h"

namespace vte {

// `x`: a float tensor on the CPU (any shape).
at::Tensor AllReduceSumWithGrad(ProcessGroup* group, const at::Tensor& x);

// The same as a function object (null group: the identity), for modules
// that must not depend on this library.
std::function<at::Tensor(const at::Tensor&)> SumOverRanksWithGrad(
    ProcessGroup* group);

}  // namespace vte

#endif  // VTE_DIST_ALL_REDUCE_WITH_GRAD_H_
