#include "trainer/common.h"

#include "absl/strings/str_cat.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int ExitCodeFor(const absl::Status& status) {
  switch (status.code()) {
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kFailedPrecondition:
      return kExitBadInput;
    default:
      return kExitFailed;
  }
}

int Fail(absl::string_view command, const absl::Status& status, int exit_code) {
  return PrintCommandError(absl::StrCat("vte-trainer ", command),
                           status.message(), exit_code);
}

int Fail(absl::string_view command, const absl::Status& status) {
  return Fail(command, status, ExitCodeFor(status));
}

absl::Status Prefixed(absl::string_view prefix, const absl::Status& status) {
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

}  // namespace vte::trainer
