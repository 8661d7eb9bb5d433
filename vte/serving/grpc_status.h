// The one place where absl::Status becomes grpc::Status (and back, for
// clients). Codes map one to one; long messages are cut so that a huge
// request cannot produce a huge error trailer.
#ifndef VTE_SERVING_GRPC_STATUS_H_
#define VTE_SERVING_GRPC_STATUS_H_

#include <grpcpp/support/status.h>

#include <cstddef>

#include "absl/status/status.h"

namespace vte::serving {

inline constexpr size_t kMaxStatusMessageBytes = 1024;

grpc::Status ToGrpcStatus(const absl::Status& status);

absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace vte::serving

#endif  // VTE_SERVING_GRPC_STATUS_H_
