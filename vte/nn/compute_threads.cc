#include "vte/nn/compute_threads.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace vte {
namespace {

// Looked up at run time: the BLAS behind libtorch is chosen by Debian's
// alternatives system and may not be OpenBLAS.
template <typename Fn>
Fn FindBlasSymbol(const char* name) {
  return reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, name));
}

}  // namespace

void SetComputeThreads(int threads) {
  threads = std::max(1, threads);
  torch::set_num_threads(threads);
  if (auto set = FindBlasSymbol<void (*)(int)>("openblas_set_num_threads"))
    set(threads);
}

std::string DescribeComputeThreads() {
  std::string blas = "no OpenBLAS found (reference BLAS is ~3x slower)";
  if (auto get = FindBlasSymbol<int (*)()>("openblas_get_num_threads")) {
    std::string config;
    if (auto cfg = FindBlasSymbol<char* (*)()>("openblas_get_config"))
      config = cfg();
    blas = absl::StrCat("openblas ", get(), " (", config, ")");
  }
  return absl::StrCat("torch ", torch::get_num_threads(), " / ", blas);
}

}  // namespace vte
