#include "vte/rl/module_archive.h"

#include <torch/torch.h>

#include "absl/strings/str_cat.h"
#include "vte/util/file_util.h"

namespace vte {

absl::Status SaveModuleAtomically(torch::nn::Module& module,
                                  absl::string_view what,
                                  const std::string& path) {
  const std::string tmp = TemporaryPathFor(path);
  try {
    torch::serialize::OutputArchive archive;
    module.save(archive);
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    return absl::UnavailableError(absl::StrCat(
        "cannot save ", what, " to ", path, ": ", e.what_without_backtrace()));
  }
  return CommitTemporaryFile(tmp, path);
}

absl::Status SaveModuleAndOptimizer(torch::nn::Module& module,
                                    torch::optim::Optimizer& optimizer,
                                    const std::string& module_key,
                                    const std::string& path) {
  try {
    torch::serialize::OutputArchive archive, m, o;
    module.save(m);
    optimizer.save(o);
    archive.write(module_key, m);
    archive.write("optimizer", o);
    archive.save_to(path);
  } catch (const c10::Error& e) {
    return absl::UnavailableError(
        absl::StrCat("cannot save ", path, ": ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

absl::Status LoadModuleAndOptimizer(torch::nn::Module& module,
                                    torch::optim::Optimizer& optimizer,
                                    const std::string& module_key,
                                    const std::string& path) {
  try {
    torch::serialize::InputArchive archive, m, o;
    archive.load_from(path);
    archive.read(module_key, m);
    archive.read("optimizer", o);
    module.load(m);
    optimizer.load(o);
  } catch (const c10::Error& e) {
    return absl::DataLossError(
        absl::StrCat("cannot load ", path, ": ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

}  // namespace vte
