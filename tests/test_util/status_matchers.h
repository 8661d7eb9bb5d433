// StatusIs(code, substring) for absl::Status, absl::StatusOr and
// grpc::Status (Debian's Abseil has no status matchers).
#ifndef VTE_TESTS_SERVING_STATUS_MATCHERS_H_
#define VTE_TESTS_SERVING_STATUS_MATCHERS_H_

#include <gmock/gmock.h>
#include <grpcpp/support/status.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vte::testing {

inline absl::Status ToAbsl(const absl::Status& s) { return s; }
template <typename T>
absl::Status ToAbsl(const absl::StatusOr<T>& s) {
  return s.status();
}
inline absl::Status ToAbsl(const grpc::Status& s) {
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()),
                      s.error_message());
}

MATCHER_P2(StatusIs, code, substring,
           ::testing::PrintToString(code) + " containing \"" +
               std::string(substring) + "\"") {
  absl::Status s = ToAbsl(arg);
  *result_listener << "status is " << s;
  return s.code() == code &&
         s.message().find(substring) != absl::string_view::npos;
}

MATCHER(IsOk, "is OK") {
  absl::Status s = ToAbsl(arg);
  *result_listener << "status is " << s;
  return s.ok();
}

MATCHER_P(IsOkAndHolds, value,
          "is OK and holds " + ::testing::PrintToString(value)) {
  if (!arg.ok()) {
    *result_listener << "status is " << arg.status();
    return false;
  }
  *result_listener << "holds " << ::testing::PrintToString(*arg);
  return *arg == value;
}

}  // namespace vte::testing

#endif  // VTE_TESTS_SERVING_STATUS_MATCHERS_H_
