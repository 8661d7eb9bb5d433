// A typed client of vte.v1.VteService and grpc.health.v1, used by
// vte-client and the tests. Every call gets a deadline (`timeout`) and
// returns the server's status as an absl::Status (code and message kept).
//
// Targets: "host:port", or "dns:///host:port" to resolve every address
// behind a name (a headless Kubernetes Service) and spread calls over them
// round-robin; gRPC keeps HTTP/2 connections open for long, so balancing
// happens per call on the client.
// StreamEmbed has its own wrapper (embed_stream.h).
//
// Thread-safe (gRPC stubs are).
#ifndef VTE_CLIENT_VTE_CLIENT_H_
#define VTE_CLIENT_VTE_CLIENT_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "vte/v1/vte_service.grpc.pb.h"

namespace vte::client {

// A channel to `target` with round-robin load balancing and a receive limit
// of `max_message_bytes`.
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           int64_t max_message_bytes = 64
                                                                       << 20);

class VteClient {
 public:
  explicit VteClient(std::shared_ptr<grpc::Channel> channel,
                     absl::Duration timeout = absl::Seconds(30));

  absl::StatusOr<v1::EmbedResponse> Embed(
      const v1::EmbedRequest& request) const;
  absl::StatusOr<v1::ClassifyResponse> Classify(
      const v1::ClassifyRequest& request) const;
  absl::StatusOr<v1::PredictReturnResponse> PredictReturn(
      const v1::PredictReturnRequest& request) const;
  absl::StatusOr<v1::ActResponse> Act(const v1::ActRequest& request) const;
  absl::StatusOr<v1::SearchResponse> Search(
      const v1::SearchRequest& request) const;
  absl::StatusOr<v1::ListModelsResponse> ListModels() const;
  absl::StatusOr<v1::GetModelMetadataResponse> GetModelMetadata(
      const std::string& model, int64_t version = 0) const;
  absl::StatusOr<v1::ReloadModelsResponse> ReloadModels() const;

  // grpc.health.v1 Check of `service` ("" = the whole server).
  absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> Health(
      const std::string& service = "") const;

  v1::VteService::Stub& stub() const { return *stub_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  absl::Duration timeout() const { return timeout_; }

 private:
  void Prepare(grpc::ClientContext* context) const;

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::VteService::Stub> stub_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
  absl::Duration timeout_;
};

}  // namespace vte::client

#endif  // VTE_CLIENT_VTE_CLIENT_H_
