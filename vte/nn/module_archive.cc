#include "vte/nn/module_archive.h"

#include <torch/torch.h>

#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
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

absl::Status LoadModuleChecked(torch::nn::Module& module,
                               absl::string_view what, const std::string& path,
                               absl::string_view expected) {
  if (!FileExists(path)) {
    return absl::NotFoundError(
        absl::StrCat("cannot load ", what, " ", path, ": no such file"));
  }
  std::vector<std::pair<std::string, std::vector<int64_t>>> shapes;
  for (const auto& p : module.named_parameters())
    shapes.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : module.named_buffers())
    shapes.emplace_back(b.key(), b.value().sizes().vec());
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    module.load(archive);
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(absl::StrCat("cannot load ", what, " ",
                                                   path, expected, ": ",
                                                   e.what_without_backtrace()));
  }
  const auto params = module.named_parameters();
  const auto buffers = module.named_buffers();
  for (const auto& [name, shape] : shapes) {
    const torch::Tensor* t = params.find(name);
    if (t == nullptr) t = buffers.find(name);
    if (t == nullptr || t->sizes().vec() != shape) {
      return absl::InvalidArgumentError(absl::StrCat(
          "cannot load ", what, " ", path, expected, ": ", name, " has shape [",
          t == nullptr ? "missing" : absl::StrJoin(t->sizes(), ", "),
          "], the config's model expects [", absl::StrJoin(shape, ", "), "]"));
    }
  }
  module.eval();
  return absl::OkStatus();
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
