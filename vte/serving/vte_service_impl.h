// vte.v1.VteService over the gRPC callback API. The handlers only resolve
// the model version, wrap the call in a task and queue it on the inference
// pool; a worker validates the request against that version's manifest,
// runs the bundle, fills the response and finishes the call (the tasks are
// in inference_tasks.h). Nothing here blocks a gRPC reaction thread:
// ListModels and GetModelMetadata answer from an in-memory snapshot, and
// ReloadModels finishes from the repository thread.
//
// Every method is registered raw (payload bytes in and out) and parses its
// own request: gRPC 1.51's callback API answers a payload that does not
// parse (bad wire format, a string that is not UTF-8) with UNIMPLEMENTED
// and no message, where the API promises INVALID_ARGUMENT. The response is
// serialised when the call finishes OK.
//
// Admin RPCs (ReloadModels) are answered only to the callers
// admin_authorization.h admits; the others get PERMISSION_DENIED.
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
#include "google/protobuf/message.h"
#include "vte/serving/admin_authorization.h"
#include "vte/serving/inference_pool.h"
#include "vte/serving/log.h"
#include "vte/serving/metrics.h"
#include "vte/serving/model_repository.h"
#include "vte/serving/rpc.h"
#include "vte/v1/server_config.pb.h"
#include "vte/v1/vte_service.grpc.pb.h"

namespace vte::serving {

// vte.v1.VteService with every method raw (see above).
using RawVteService = v1::VteService::WithRawCallbackMethod_Embed<
    v1::VteService::WithRawCallbackMethod_Classify<
        v1::VteService::WithRawCallbackMethod_PredictReturn<
            v1::VteService::WithRawCallbackMethod_Act<
                v1::VteService::WithRawCallbackMethod_ListModels<
                    v1::VteService::WithRawCallbackMethod_GetModelMetadata<
                        v1::VteService::WithRawCallbackMethod_ReloadModels<
                            v1::VteService::WithRawCallbackMethod_Search<
                                v1::VteService::
                                    WithRawCallbackMethod_StreamEmbed<
                                        v1::VteService::Service>>>>>>>>>;

class StreamRegistry;  // stream_embed.h

class VteServiceImpl final : public RawVteService {
 public:
  // Everything must outlive the service (and every call it started).
  struct Options {
    v1::ServerConfig config;  // with defaults applied
    ModelRepository* repository = nullptr;
    InferencePool* pool = nullptr;
    ServingMetrics* metrics = nullptr;
  };
  explicit VteServiceImpl(Options options);
  ~VteServiceImpl() override;

  grpc::ServerUnaryReactor* Embed(grpc::CallbackServerContext* context,
                                  const grpc::ByteBuffer* request,
                                  grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* Classify(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* PredictReturn(grpc::CallbackServerContext* context,
                                          const grpc::ByteBuffer* request,
                                          grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* Act(grpc::CallbackServerContext* context,
                                const grpc::ByteBuffer* request,
                                grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListModels(grpc::CallbackServerContext* context,
                                       const grpc::ByteBuffer* request,
                                       grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetModelMetadata(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ReloadModels(grpc::CallbackServerContext* context,
                                         const grpc::ByteBuffer* request,
                                         grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* Search(grpc::CallbackServerContext* context,
                                   const grpc::ByteBuffer* request,
                                   grpc::ByteBuffer* response) override;
  // A stream's state and its reactor live in stream_embed.cc.
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* StreamEmbed(
      grpc::CallbackServerContext* context) override;

  // The state every call carries until it finishes.
  class Call {
   public:
    Call(const VteServiceImpl* service, Rpc rpc,
         grpc::CallbackServerContext* context);
    // Parses the payload into `request` and keeps it and `response` (the
    // call owns both from now on); on OK, Finish serialises `response` into
    // `wire_response`. A payload that does not parse finishes the call with
    // INVALID_ARGUMENT; returns whether to go on.
    bool Adopt(const grpc::ByteBuffer& wire_request,
               grpc::ByteBuffer* wire_response,
               std::unique_ptr<google::protobuf::Message> request,
               std::unique_ptr<google::protobuf::Message> response);
    // Counts, times and (if failed) logs the call, then finishes it. The
    // context may be gone once this returns.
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
    std::unique_ptr<google::protobuf::Message> request_, response_;
    grpc::ByteBuffer* wire_response_ = nullptr;
  };

  const v1::ServerConfig& config() const { return options_.config; }
  ServingMetrics* metrics() const { return options_.metrics; }
  ModelRepository& repository() const { return *options_.repository; }
  InferencePool& pool() const { return *options_.pool; }
  bool draining() const { return draining_; }
  // Logs a failed call (rate-limited), as every RPC does.
  void LogFailure(Rpc rpc, const std::string& model, const absl::Status& status,
                  const std::string& peer) const;

  // From now on new calls are answered UNAVAILABLE ("draining"); calls
  // already started run to the end.
  void StartDraining();
  // Waits until no call is in flight or `deadline` passes; returns whether
  // all calls finished.
  bool WaitIdle(absl::Time deadline) const;
  int64_t in_flight() const;

 private:
  // Refuses an admin call its peer may not make (PERMISSION_DENIED, see
  // admin_authorization.h) and any call while draining, finishing it;
  // returns whether to go on. Every handler calls it.
  bool Admit(Call& call) const;
  // Resolves the model version or finishes the call; returns whether to go on.
  bool Resolve(Call& call, const v1::ModelSpec& spec,
               ServableRef* servable) const;
  // The inference RPCs: parses the payload, resolves the model and hands
  // the call's inference task (inference_tasks.h) to the inference pool.
  template <typename Request, typename Response>
  grpc::ServerUnaryReactor* SubmitToPool(Rpc rpc,
                                         grpc::CallbackServerContext* context,
                                         const grpc::ByteBuffer* wire_request,
                                         grpc::ByteBuffer* wire_response);

  const Options options_;
  const AdminPolicy admin_policy_;
  mutable LogRateLimiter error_log_limiter_;
  std::atomic<bool> draining_{false};
  mutable std::mutex in_flight_mu_;
  mutable std::condition_variable idle_;
  mutable int64_t in_flight_ = 0;  // guarded by in_flight_mu_
  std::unique_ptr<StreamRegistry> streams_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_VTE_SERVICE_IMPL_H_
