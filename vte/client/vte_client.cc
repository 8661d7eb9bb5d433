#include "vte/client/vte_client.h"

#include <utility>

#include "absl/time/clock.h"
#include "vte/serving/grpc_status.h"

namespace vte::client {
namespace {

template <typename Response, typename Call>
absl::StatusOr<Response> Unary(Call&& call) {
  Response response;
  grpc::Status status = call(&response);
  if (!status.ok()) return serving::FromGrpcStatus(status);
  return response;
}

}  // namespace

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           int64_t max_message_bytes) {
  grpc::ChannelArguments args;
  args.SetLoadBalancingPolicyName("round_robin");
  args.SetMaxReceiveMessageSize(static_cast<int>(max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(max_message_bytes));
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(),
                                   args);
}

VteClient::VteClient(std::shared_ptr<grpc::Channel> channel,
                     absl::Duration timeout)
    : channel_(std::move(channel)),
      stub_(v1::VteService::NewStub(channel_)),
      health_(grpc::health::v1::Health::NewStub(channel_)),
      timeout_(timeout) {}

void VteClient::Prepare(grpc::ClientContext* context) const {
  context->set_deadline(absl::ToChronoTime(absl::Now() + timeout_));
}

absl::StatusOr<v1::EmbedResponse> VteClient::Embed(
    const v1::EmbedRequest& request) const {
  return Unary<v1::EmbedResponse>([&](v1::EmbedResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->Embed(&c, request, r);
  });
}

absl::StatusOr<v1::SearchResponse> VteClient::Search(
    const v1::SearchRequest& request) const {
  return Unary<v1::SearchResponse>([&](v1::SearchResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->Search(&c, request, r);
  });
}

absl::StatusOr<v1::ClassifyResponse> VteClient::Classify(
    const v1::ClassifyRequest& request) const {
  return Unary<v1::ClassifyResponse>([&](v1::ClassifyResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->Classify(&c, request, r);
  });
}

absl::StatusOr<v1::PredictReturnResponse> VteClient::PredictReturn(
    const v1::PredictReturnRequest& request) const {
  return Unary<v1::PredictReturnResponse>([&](v1::PredictReturnResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->PredictReturn(&c, request, r);
  });
}

absl::StatusOr<v1::ActResponse> VteClient::Act(
    const v1::ActRequest& request) const {
  return Unary<v1::ActResponse>([&](v1::ActResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->Act(&c, request, r);
  });
}

absl::StatusOr<v1::ListModelsResponse> VteClient::ListModels() const {
  return Unary<v1::ListModelsResponse>([&](v1::ListModelsResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->ListModels(&c, v1::ListModelsRequest(), r);
  });
}

absl::StatusOr<v1::GetModelMetadataResponse> VteClient::GetModelMetadata(
    const std::string& model, int64_t version) const {
  v1::GetModelMetadataRequest request;
  request.mutable_model_spec()->set_name(model);
  request.mutable_model_spec()->set_version(version);
  return Unary<v1::GetModelMetadataResponse>(
      [&](v1::GetModelMetadataResponse* r) {
        grpc::ClientContext c;
        Prepare(&c);
        return stub_->GetModelMetadata(&c, request, r);
      });
}

absl::StatusOr<v1::ReloadModelsResponse> VteClient::ReloadModels() const {
  return Unary<v1::ReloadModelsResponse>([&](v1::ReloadModelsResponse* r) {
    grpc::ClientContext c;
    Prepare(&c);
    return stub_->ReloadModels(&c, v1::ReloadModelsRequest(), r);
  });
}

absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus>
VteClient::Health(const std::string& service) const {
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  auto response = Unary<grpc::health::v1::HealthCheckResponse>(
      [&](grpc::health::v1::HealthCheckResponse* r) {
        grpc::ClientContext c;
        Prepare(&c);
        return health_->Check(&c, request, r);
      });
  if (!response.ok()) return response.status();
  return response->status();
}

}  // namespace vte::client
