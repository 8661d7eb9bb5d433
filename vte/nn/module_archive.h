// Saving and loading libtorch modules as archive files: a trained model
// on its own (atomically, for bundles and exports), or a training run's
// model with its optimiser (for resumable checkpoints).
#ifndef VTE_NN_MODULE_ARCHIVE_H_
#define VTE_NN_MODULE_ARCHIVE_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace torch {
namespace nn {
class Module;
}  // namespace nn
namespace optim {
class Optimizer;
}  // namespace optim
}  // namespace torch

namespace vte {

// Saves `module`'s parameters and buffers to `path` atomically (a reader
// sees the old file or the new one). `what` names it in the error, e.g.
// "VTE". Unavailable on failure.
absl::Status SaveModuleAtomically(torch::nn::Module& module,
                                  absl::string_view what,
                                  const std::string& path);

// Loads the module saved at `path` into `module`, which the caller has
// built to the shapes its config gives, and puts it in eval mode. Torch's
// loader adopts whatever shape the file holds, so every parameter and
// buffer is checked against the shape it had before loading: a file saved
// for another config is refused, naming the tensor and both shapes.
// `what` names the model in messages ("VTE"), `expected` optionally
// describes the config (" (obs 11, act 3)"). NotFound without the file,
// InvalidArgument when it does not load or does not fit.
absl::Status LoadModuleChecked(torch::nn::Module& module,
                               absl::string_view what, const std::string& path,
                               absl::string_view expected = "");

// A training run's module and optimiser state in one archive at `path`
// (keys `module_key` and "optimizer"). Unavailable / DataLoss on failure.
absl::Status SaveModuleAndOptimizer(torch::nn::Module& module,
                                    torch::optim::Optimizer& optimizer,
                                    const std::string& module_key,
                                    const std::string& path);
absl::Status LoadModuleAndOptimizer(torch::nn::Module& module,
                                    torch::optim::Optimizer& optimizer,
                                    const std::string& module_key,
                                    const std::string& path);

}  // namespace vte

#endif  // VTE_NN_MODULE_ARCHIVE_H_
