// vte.v1.VteService over the gRPC callback API. The handlers only resolve
// the model version, wrap the call in a task and queue it on the inference
// pool; a worker validates the request against that version's manifest,
// runs the bundle, fills the response and finishes the call. Nothing here
// blocks a gRPC reaction thread: ListModels and GetModelMetadata answer from
// an in-memory snapshot, and ReloadModels finishes from the repository
// thread.
//
// Every finished call is counted and timed (ServingMetrics) and every failed
// one logged, rate-limited.
#ifndef VTE_SERVING_VTE_SERVICE_IMPL_H_
#define VTE_SERVING_VTE_SERVICE_IMPL_H_

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "vte/serving/inference_pool.h"
#include "vte/serving/log.h"
#include "vte/serving/metrics.h"
#include "vte/serving/model_repository.h"
#include "vte/v1/server_config.pb.h"
#include "vte/v1/vte_service.grpc.pb.h"

namespace vte::serving {

class VteServiceImpl final : public v1::VteService::CallbackService {
 public:
  // Everything must outlive the service (and every call it started).
  struct Options {
    v1::ServerConfig config;  // with defaults applied
    ModelRepository* repository = nullptr;
    InferencePool* pool = nullptr;
    ServingMetrics* metrics = nullptr;
  };
  explicit VteServiceImpl(Options options);

  grpc::ServerUnaryReactor* Embed(grpc::CallbackServerContext* context,
                                  const v1::EmbedRequest* request,
                                  v1::EmbedResponse* response) override;
  grpc::ServerUnaryReactor* Classify(grpc::CallbackServerContext* context,
                                     const v1::ClassifyRequest* request,
                                     v1::ClassifyResponse* response) override;
  grpc::ServerUnaryReactor* PredictReturn(
      grpc::CallbackServerContext* context,
      const v1::PredictReturnRequest* request,
      v1::PredictReturnResponse* response) override;
  grpc::ServerUnaryReactor* Act(grpc::CallbackServerContext* context,
                                const v1::ActRequest* request,
                                v1::ActResponse* response) override;
  grpc::ServerUnaryReactor* ListModels(
      grpc::CallbackServerContext* context,
      const v1::ListModelsRequest* request,
      v1::ListModelsResponse* response) override;
  grpc::ServerUnaryReactor* GetModelMetadata(
      grpc::CallbackServerContext* context,
      const v1::GetModelMetadataRequest* request,
      v1::GetModelMetadataResponse* response) override;
  grpc::ServerUnaryReactor* ReloadModels(
      grpc::CallbackServerContext* context,
      const v1::ReloadModelsRequest* request,
      v1::ReloadModelsResponse* response) override;

  // The state every call carries until it finishes.
  class Call {
   public:
    Call(const VteServiceImpl* service, Rpc rpc,
         grpc::CallbackServerContext* context);
    // Counts, times and (if failed) logs the call, then finishes it. The
    // context, request and response may be gone once this returns.
    void Finish(const absl::Status& status);
    grpc::CallbackServerContext* context() const { return context_; }
    grpc::ServerUnaryReactor* reactor() const { return reactor_; }
    Rpc rpc() const { return rpc_; }
    const VteServiceImpl& service() const { return *service_; }
    void set_model(const std::string& model) { model_ = model; }

   private:
    const VteServiceImpl* service_;
    Rpc rpc_;
    grpc::CallbackServerContext* context_;
    grpc::ServerUnaryReactor* reactor_;
    absl::Time start_;
    std::string model_;
  };

  const v1::ServerConfig& config() const { return options_.config; }
  ServingMetrics* metrics() const { return options_.metrics; }

  // From now on new calls are answered UNAVAILABLE ("draining"); calls
  // already started run to the end.
  void StartDraining();
  // Waits until no call is in flight or `deadline` passes; returns whether
  // all calls finished.
  bool WaitIdle(absl::Time deadline) const;
  int64_t in_flight() const;

 private:
  // Refuses the call while draining (and finishes it); returns whether to go
  // on.
  bool Admit(Call& call) const;
  // Resolves the model version or finishes the call; returns whether to go on.
  bool Resolve(Call& call, const v1::ModelSpec& spec,
               ServableRef* servable) const;

  const Options options_;
  mutable LogRateLimiter error_log_limiter_;
  std::atomic<bool> draining_{false};
  mutable std::mutex in_flight_mu_;
  mutable std::condition_variable idle_;
  mutable int64_t in_flight_ = 0;  // guarded by in_flight_mu_
};

}  // namespace vte::serving

#endif  // VTE_SERVING_VTE_SERVICE_IMPL_H_
