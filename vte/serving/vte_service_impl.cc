#include "vte/serving/vte_service_impl.h"

#include <memory>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "vte/serving/grpc_status.h"
#include "vte/serving/inference_tasks.h"
#include "vte/serving/request_validation.h"
#include "vte/serving/stream_embed.h"

namespace vte::serving {
namespace {

// Call::Adopt with the method's message types.
template <typename Request, typename Response>
bool Parse(VteServiceImpl::Call& call, const grpc::ByteBuffer* wire_request,
           grpc::ByteBuffer* wire_response, const Request** request,
           Response** response) {
  auto q = std::make_unique<Request>();
  auto r = std::make_unique<Response>();
  *request = q.get();
  *response = r.get();
  return call.Adopt(*wire_request, wire_response, std::move(q), std::move(r));
}

v1::ReloadModelsResponse::Change::Kind ToProto(
    ModelRepository::Change::Kind kind) {
  switch (kind) {
    case ModelRepository::Change::Kind::kLoaded:
      return v1::ReloadModelsResponse::Change::LOADED;
    case ModelRepository::Change::Kind::kUnloaded:
      return v1::ReloadModelsResponse::Change::UNLOADED;
    case ModelRepository::Change::Kind::kFailed:
      return v1::ReloadModelsResponse::Change::FAILED;
    case ModelRepository::Change::Kind::kRetiring:
      return v1::ReloadModelsResponse::Change::RETIRING;
  }
  return v1::ReloadModelsResponse::Change::KIND_UNSPECIFIED;
}

}  // namespace

VteServiceImpl::Call::Call(const VteServiceImpl* service, Rpc rpc,
                           grpc::CallbackServerContext* context)
    : service_(service),
      rpc_(rpc),
      context_(context),
      reactor_(context->DefaultReactor()),
      start_(absl::Now()) {
  std::lock_guard<std::mutex> lock(service_->in_flight_mu_);
  ++service_->in_flight_;
}

bool VteServiceImpl::Call::Adopt(
    const grpc::ByteBuffer& wire_request, grpc::ByteBuffer* wire_response,
    std::unique_ptr<google::protobuf::Message> request,
    std::unique_ptr<google::protobuf::Message> response) {
  request_ = std::move(request);
  response_ = std::move(response);
  // (no buffer at all is an empty message)
  if (wire_request.Valid()) {
    grpc::ByteBuffer payload(wire_request);  // shares the slices
    if (!grpc::SerializationTraits<google::protobuf::Message>::Deserialize(
             &payload, request_.get())
             .ok()) {
      response_.reset();
      Finish(absl::InvalidArgumentError(absl::StrCat(
          "request: the payload is not a valid ",
          request_->GetDescriptor()->full_name(),
          " (malformed protobuf, or a string field that is not UTF-8)")));
      return false;
    }
  }
  wire_response_ = wire_response;
  return true;
}

void VteServiceImpl::Call::Finish(const absl::Status& given) {
  absl::Status status = given;
  if (status.ok() && response_ != nullptr) {
    bool own_buffer = false;
    grpc::Status s =
        grpc::SerializationTraits<google::protobuf::Message>::Serialize(
            *response_, wire_response_, &own_buffer);
    if (!s.ok()) {
      status = absl::InternalError(
          absl::StrCat("response: cannot serialise: ", s.error_message()));
    }
  }
  if (ServingMetrics* m = service_->metrics()) {
    m->RecordRequest(rpc_, model_, status.code(), absl::Now() - start_);
  }
  if (!status.ok())
    service_->LogFailure(rpc_, model_, status, context_->peer());
  reactor_->Finish(ToGrpcStatus(status));
  std::lock_guard<std::mutex> lock(service_->in_flight_mu_);
  if (--service_->in_flight_ == 0) service_->idle_.notify_all();
}

void VteServiceImpl::LogFailure(Rpc rpc, const std::string& model,
                                const absl::Status& status,
                                const std::string& peer) const {
  int64_t suppressed = 0;
  if (!error_log_limiter_.Allow(&suppressed)) return;
  const bool server_fault = status.code() == absl::StatusCode::kInternal ||
                            status.code() == absl::StatusCode::kUnknown ||
                            status.code() == absl::StatusCode::kDataLoss;
  Log(server_fault ? LogLevel::kError : LogLevel::kWarning, "request_failed",
      {{"method", RpcName(rpc)},
       {"model", model},
       {"code", StatusCodeName(status.code())},
       {"error", status.message()},
       {"peer", peer},
       {"suppressed", suppressed}});
}

void VteServiceImpl::StartDraining() { draining_ = true; }

bool VteServiceImpl::WaitIdle(absl::Time deadline) const {
  std::unique_lock<std::mutex> lock(in_flight_mu_);
  return idle_.wait_until(lock, absl::ToChronoTime(deadline),
                          [&] { return in_flight_ == 0; });
}

int64_t VteServiceImpl::in_flight() const {
  std::lock_guard<std::mutex> lock(in_flight_mu_);
  return in_flight_;
}

bool VteServiceImpl::Admit(Call& call) const {
  if (IsAdminRpc(call.rpc())) {
    absl::Status allowed = admin_policy_.Authorize(
        RpcName(call.rpc()),
        PeerIdentityOf(call.context()->auth_context().get()));
    if (!allowed.ok()) {
      call.Finish(allowed);
      return false;
    }
  }
  if (!draining_) return true;
  call.Finish(absl::UnavailableError(
      "the server is draining (shutting down); retry elsewhere"));
  return false;
}

VteServiceImpl::VteServiceImpl(Options options)
    : options_(std::move(options)),
      admin_policy_(options_.config),
      error_log_limiter_(options_.config.error_logs_per_second()),
      streams_(std::make_unique<StreamRegistry>(this)) {}

VteServiceImpl::~VteServiceImpl() = default;

bool VteServiceImpl::Resolve(Call& call, const v1::ModelSpec& spec,
                             ServableRef* servable) const {
  call.set_model(spec.name());
  if (!Admit(call)) return false;
  if (auto s = ValidateModelSpec(spec); !s.ok()) {
    call.Finish(s);
    return false;
  }
  auto found = options_.repository->Get(spec.name(), spec.version());
  if (!found.ok()) {
    call.Finish(found.status());
    return false;
  }
  *servable = *std::move(found);
  return true;
}

template <typename Request, typename Response>
grpc::ServerUnaryReactor* VteServiceImpl::SubmitToPool(
    Rpc rpc, grpc::CallbackServerContext* context,
    const grpc::ByteBuffer* wire_request, grpc::ByteBuffer* wire_response) {
  auto call = std::make_unique<Call>(this, rpc, context);
  grpc::ServerUnaryReactor* reactor = call->reactor();
  const Request* request;
  Response* response;
  if (!Parse(*call, wire_request, wire_response, &request, &response))
    return reactor;
  ServableRef servable;
  if (Resolve(*call, request->model_spec(), &servable)) {
    options_.pool
        ->Submit(MakeInferenceTask(std::move(call), std::move(servable),
                                   request, response))
        .IgnoreError();  // a refused call was finished with the reason
  }
  return reactor;
}

grpc::ServerUnaryReactor* VteServiceImpl::Embed(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<v1::EmbedRequest, v1::EmbedResponse>(
      Rpc::kEmbed, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::Classify(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<v1::ClassifyRequest, v1::ClassifyResponse>(
      Rpc::kClassify, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::PredictReturn(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<v1::PredictReturnRequest, v1::PredictReturnResponse>(
      Rpc::kPredictReturn, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::Act(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<v1::ActRequest, v1::ActResponse>(
      Rpc::kAct, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::Search(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<v1::SearchRequest, v1::SearchResponse>(
      Rpc::kSearch, context, wire_request, wire_response);
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
VteServiceImpl::StreamEmbed(grpc::CallbackServerContext* context) {
  return streams_->Open(context);
}

grpc::ServerUnaryReactor* VteServiceImpl::ListModels(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  Call call(this, Rpc::kListModels, context);
  grpc::ServerUnaryReactor* reactor = call.reactor();
  const v1::ListModelsRequest* request;
  v1::ListModelsResponse* response;
  if (!Parse(call, wire_request, wire_response, &request, &response))
    return reactor;
  if (!Admit(call)) return reactor;
  for (const ModelRepository::ModelState& m : options_.repository->List()) {
    v1::ModelSummary* s = response->add_models();
    s->set_name(m.name);
    s->set_env_id(m.env_id);
    s->set_latest_version(m.latest_version);
    for (const ModelRepository::VersionState& v : m.versions) {
      v1::ModelVersionStatus* vs = s->add_versions();
      vs->set_version(v.version);
      vs->set_state(v.retiring    ? v1::ModelVersionStatus::RETIRING
                    : v.available ? v1::ModelVersionStatus::AVAILABLE
                                  : v1::ModelVersionStatus::FAILED);
      vs->set_error(v.error);
    }
  }
  call.Finish(absl::OkStatus());
  return reactor;
}

grpc::ServerUnaryReactor* VteServiceImpl::GetModelMetadata(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  Call call(this, Rpc::kGetModelMetadata, context);
  grpc::ServerUnaryReactor* reactor = call.reactor();
  const v1::GetModelMetadataRequest* request;
  v1::GetModelMetadataResponse* response;
  if (!Parse(call, wire_request, wire_response, &request, &response))
    return reactor;
  ServableRef servable;
  if (!Resolve(call, request->model_spec(), &servable)) return reactor;
  const v1::ModelManifest& m = servable.bundle->manifest();
  response->mutable_model_spec()->set_name(request->model_spec().name());
  response->mutable_model_spec()->set_version(servable.version);
  response->set_env_id(m.env_id());
  response->set_obs_dim(m.obs_dim());
  response->set_act_dim(m.act_dim());
  response->set_embedding_dim(m.embedding_dim());
  *response->mutable_level_names() = m.level_names();
  for (int64_t v :
       options_.repository->AvailableVersions(request->model_spec().name())) {
    response->add_loaded_versions(v);
  }
  *response->mutable_manifest() = m;
  const v1::ServerLimits& l = options_.config.limits();
  v1::ServingLimits* out = response->mutable_limits();
  out->set_max_steps_per_trajectory(l.max_steps_per_trajectory());
  out->set_max_trajectories_per_call(l.max_trajectories_per_call());
  out->set_max_states_per_call(l.max_states_per_call());
  out->set_max_total_steps_per_call(l.max_total_steps_per_call());
  out->set_max_message_bytes(l.max_message_bytes());
  out->set_max_search_k(l.max_search_k());
  out->set_max_streams(options_.config.streaming().max_streams());
  out->set_stream_idle_timeout_seconds(
      options_.config.streaming().idle_timeout_seconds());
  call.Finish(absl::OkStatus());
  return reactor;
}

grpc::ServerUnaryReactor* VteServiceImpl::ReloadModels(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  auto call = std::make_shared<Call>(this, Rpc::kReloadModels, context);
  grpc::ServerUnaryReactor* reactor = call->reactor();
  const v1::ReloadModelsRequest* request;
  v1::ReloadModelsResponse* response;
  if (!Parse(*call, wire_request, wire_response, &request, &response))
    return reactor;
  if (!Admit(*call)) return reactor;
  // loading takes seconds: answer from the repository thread
  options_.repository->ReloadAsync(
      [call,
       response](absl::StatusOr<std::vector<ModelRepository::Change>> changes) {
        if (!changes.ok()) return call->Finish(changes.status());
        for (const ModelRepository::Change& c : *changes) {
          v1::ReloadModelsResponse::Change* out = response->add_changes();
          out->set_model(c.model);
          out->set_version(c.version);
          out->set_kind(ToProto(c.kind));
          out->set_error(c.error);
        }
        call->Finish(absl::OkStatus());
      });
  return reactor;
}

}  // namespace vte::serving
