// Status propagation helpers. Debian's Abseil (20220623) ships absl::Status
// but not the RETURN_IF_ERROR / ASSIGN_OR_RETURN macros, so we keep our own.
#ifndef VTE_UTIL_STATUS_MACROS_H_
#define VTE_UTIL_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define VTE_STATUS_CONCAT_INNER_(a, b) a##b
#define VTE_STATUS_CONCAT_(a, b) VTE_STATUS_CONCAT_INNER_(a, b)

// Returns from the enclosing function if `expr` yields a non-OK status.
#define VTE_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::absl::Status vte_status_ = (expr);       \
    if (!vte_status_.ok()) return vte_status_; \
  } while (false)

// `VTE_ASSIGN_OR_RETURN(auto x, MakeX());` assigns the value of a StatusOr or
// returns its status.
#define VTE_ASSIGN_OR_RETURN(lhs, expr)                                        \
  VTE_ASSIGN_OR_RETURN_IMPL_(VTE_STATUS_CONCAT_(vte_statusor_, __LINE__), lhs, \
                             expr)
#define VTE_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  if (!tmp.ok()) return tmp.status();              \
  lhs = std::move(tmp).value()

#endif  // VTE_UTIL_STATUS_MACROS_H_
