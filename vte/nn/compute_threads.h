// Sets the two CPU thread pools libtorch uses: its own intra-op pool and
// OpenBLAS's (Debian's libtorch sends Linear layers to OpenBLAS, whose pool
// torch::set_num_threads does not control; the two fighting over 2 cores was
// measured 3-4x slower).
#ifndef VTE_NN_COMPUTE_THREADS_H_
#define VTE_NN_COMPUTE_THREADS_H_

#include <string>

namespace vte {

// Sets both pools to `threads` (>= 1); call before any tensor work.
void SetComputeThreads(int threads);

// "torch 1 / openblas 1 (openblas-pthread)": what is in effect, for logs.
std::string DescribeComputeThreads();

}  // namespace vte

#endif  // VTE_NN_COMPUTE_THREADS_H_
