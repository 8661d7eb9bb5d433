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
// Transport: plaintext, or TLS (optionally with a client certificate)
// described by a ChannelSecurity, which mirrors vte-client's --tls_* flags.
// A client made by Connect rewrites failures to connect that come from TLS
// (a certificate another CA issued, a server that wants a client
// certificate, a plaintext listener) into messages that say so.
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

// A plaintext channel to `target` with round-robin load balancing and a
// receive limit of `max_message_bytes`.
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           int64_t max_message_bytes = 64
                                                                       << 20);

// How a channel is secured: plaintext without ca_file, else TLS. The files
// are PEM.
struct ChannelSecurity {
  // CA certificates the server's certificate must chain to (--tls_ca).
  std::string ca_file;
  // The client's certificate chain and key for mutual TLS (--tls_cert,
  // --tls_key): both or neither.
  std::string cert_file;
  std::string key_file;
  // The name the server's certificate must carry, instead of the target's
  // host (--tls_server_name).
  std::string server_name;
  bool tls() const { return !ca_file.empty(); }
};

// The same channel secured by `security`. The files are read and checked
// now; errors name the flag and the file (InvalidArgument, or NotFound for
// a missing file), including a client certificate that is not valid now.
absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const std::string& target, const ChannelSecurity& security,
    int64_t max_message_bytes = 64 << 20);

// `status` of a call on a channel to `target` made with `security`. A
// failure to connect (UNAVAILABLE) that TLS explains (the server's
// certificate does not verify against ca_file, the server does not speak
// TLS, it closed the connection after the handshake as one that refuses the
// client certificate does) gets a message that says what to check, with
// gRPC's message kept in brackets; anything else comes back unchanged.
absl::Status ExplainConnectionFailure(const absl::Status& status,
                                      const std::string& target,
                                      const ChannelSecurity& security);

class VteClient {
 public:
  // Statuses as the server or gRPC gave them.
  explicit VteClient(std::shared_ptr<grpc::Channel> channel,
                     absl::Duration timeout = absl::Seconds(30));
  // `channel` was made for `target` with `security`: connection failures
  // are explained (ExplainConnectionFailure).
  VteClient(std::shared_ptr<grpc::Channel> channel, absl::Duration timeout,
            std::string target, ChannelSecurity security);
  // MakeChannel(target, security) and the client over it.
  static absl::StatusOr<VteClient> Connect(
      const std::string& target, const ChannelSecurity& security,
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
  // Runs `call` (grpc::Status(Response*)) and converts its status.
  template <typename Response, typename Call>
  absl::StatusOr<Response> Unary(Call&& call) const;

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::VteService::Stub> stub_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
  absl::Duration timeout_;
  bool explain_failures_ = false;
  std::string target_;
  ChannelSecurity security_;
};

}  // namespace vte::client

#endif  // VTE_CLIENT_VTE_CLIENT_H_
