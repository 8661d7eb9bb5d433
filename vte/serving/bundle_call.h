// Calling a Bundle method from the serving path. A bundle must answer with a
// status and never throw, and must answer as many values as its inputs ask
// for; a bundle that does either is a server bug, which a call reports as
// INTERNAL instead of crashing the process or reading past an answer.
//
// Both helpers are stateless and thread-safe.
#ifndef VTE_SERVING_BUNDLE_CALL_H_
#define VTE_SERVING_BUNDLE_CALL_H_

#include <cstdint>
#include <exception>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace vte::serving {

// f(), an absl::Status; an exception escaping f becomes INTERNAL
// "<method>: <what()>".
template <typename F>
absl::Status CallBundle(absl::string_view method, F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat(method, ": ", e.what()));
  }
}

// OK when `method` answered `expected` values; INTERNAL
// "<method>: the model answered the wrong number of values" otherwise.
inline absl::Status CheckAnswerSize(absl::string_view method, int64_t values,
                                    int64_t expected) {
  if (values == expected) return absl::OkStatus();
  return absl::InternalError(
      absl::StrCat(method, ": the model answered the wrong number of values"));
}

}  // namespace vte::serving

#endif  // VTE_SERVING_BUNDLE_CALL_H_
