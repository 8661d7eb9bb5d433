#include "vte/serving/rpc.h"

namespace vte::serving {

absl::string_view RpcName(Rpc rpc) {
  switch (rpc) {
    case Rpc::kEmbed:
      return "Embed";
    case Rpc::kClassify:
      return "Classify";
    case Rpc::kPredictReturn:
      return "PredictReturn";
    case Rpc::kAct:
      return "Act";
    case Rpc::kListModels:
      return "ListModels";
    case Rpc::kGetModelMetadata:
      return "GetModelMetadata";
    case Rpc::kReloadModels:
      return "ReloadModels";
    case Rpc::kSearch:
      return "Search";
    case Rpc::kStreamEmbed:
      return "StreamEmbed";
  }
  return "unknown";
}

bool IsAdminRpc(Rpc rpc) { return rpc == Rpc::kReloadModels; }

}  // namespace vte::serving
