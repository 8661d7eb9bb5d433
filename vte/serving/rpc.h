// The methods of vte.v1.VteService, as the server counts, times and logs
// them (metric `method` labels, log `method` fields).
#ifndef VTE_SERVING_RPC_H_
#define VTE_SERVING_RPC_H_

#include "absl/strings/string_view.h"

namespace vte::serving {

enum class Rpc {
  kEmbed,
  kClassify,
  kPredictReturn,
  kAct,
  kListModels,
  kGetModelMetadata,
  kReloadModels,
  kSearch,
  kStreamEmbed,
};
inline constexpr int kNumRpcs = 9;

// The RPC's method name as in the proto, e.g. "PredictReturn".
absl::string_view RpcName(Rpc rpc);

// Whether `rpc` changes the server rather than answering from it
// (ReloadModels); such calls are authorized by admin_authorization.h.
bool IsAdminRpc(Rpc rpc);

}  // namespace vte::serving

#endif  // VTE_SERVING_RPC_H_
