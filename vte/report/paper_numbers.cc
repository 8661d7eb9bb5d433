#include "vte/report/paper_numbers.h"

#include <set>

#include "absl/strings/str_cat.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"

namespace vte {

absl::StatusOr<vte::v1::PaperNumbers> ReadPaperNumbers(
    const std::string& path) {
  VTE_ASSIGN_OR_RETURN(vte::v1::PaperNumbers numbers,
                       ReadTextProto<vte::v1::PaperNumbers>(path));
  std::set<std::string> envs;
  for (const auto& env : numbers.envs()) {
    if (env.env_id().empty() || !envs.insert(env.env_id()).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": env_id \"", env.env_id(), "\" is empty or repeated"));
    }
    if (env.level_returns_size() > 3) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": ", env.env_id(), " has more than three level_returns"));
    }
    std::set<std::string> methods;
    for (const auto& m : env.methods()) {
      if (m.method().empty() || !methods.insert(m.method()).second) {
        return absl::InvalidArgumentError(
            absl::StrCat(path, ": ", env.env_id(), ": method \"", m.method(),
                         "\" is empty or repeated"));
      }
    }
  }
  return numbers;
}

const vte::v1::PaperEnvNumbers* PaperFiguresFor(
    const vte::v1::PaperNumbers& numbers, absl::string_view env_id) {
  for (const auto& env : numbers.envs()) {
    if (env.env_id() == env_id) return &env;
  }
  return nullptr;
}

const vte::v1::PaperMethodNumbers* PaperFiguresFor(
    const vte::v1::PaperEnvNumbers& env, absl::string_view method) {
  for (const auto& m : env.methods()) {
    if (m.method() == method) return &m;
  }
  return nullptr;
}

}  // namespace vte
