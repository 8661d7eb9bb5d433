#include "vte/client/vte_client.h"

#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "vte/serving/grpc_status.h"
#include "vte/serving/tls_files.h"

namespace vte::client {
namespace {

grpc::ChannelArguments ChannelArgs(int64_t max_message_bytes) {
  grpc::ChannelArguments args;
  args.SetLoadBalancingPolicyName("round_robin");
  args.SetMaxReceiveMessageSize(static_cast<int>(max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(max_message_bytes));
  return args;
}

// The SSL options for `security` (TLS on), its files read and checked.
absl::StatusOr<grpc::SslCredentialsOptions> SslOptions(
    const ChannelSecurity& security) {
  if (security.cert_file.empty() != security.key_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls_cert and --tls_key: give both (mutual TLS) or neither");
  }
  grpc::SslCredentialsOptions ssl;
  auto roots = serving::ReadCertificateBundle({"--tls_ca", security.ca_file});
  if (!roots.ok()) return roots.status();
  ssl.pem_root_certs = *std::move(roots);
  if (security.cert_file.empty()) return ssl;
  const serving::PemSource cert = {"--tls_cert", security.cert_file};
  auto identity =
      serving::ReadCertifiedKey(cert, {"--tls_key", security.key_file});
  if (!identity.ok()) return identity.status();
  // a server refuses an expired certificate without saying why
  if (auto s = serving::CheckValidAt(*identity, cert, absl::Now()); !s.ok())
    return s;
  ssl.pem_cert_chain = std::move(identity->cert_chain);
  ssl.pem_private_key = std::move(identity->private_key);
  return ssl;
}

}  // namespace

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           int64_t max_message_bytes) {
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(),
                                   ChannelArgs(max_message_bytes));
}

absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const std::string& target, const ChannelSecurity& security,
    int64_t max_message_bytes) {
  if (!security.tls()) {
    if (!security.cert_file.empty() || !security.key_file.empty() ||
        !security.server_name.empty()) {
      return absl::InvalidArgumentError(
          "--tls_cert, --tls_key and --tls_server_name need --tls_ca (the "
          "CA that issued the server's certificate)");
    }
    return MakeChannel(target, max_message_bytes);
  }
  auto ssl = SslOptions(security);
  if (!ssl.ok()) return ssl.status();
  grpc::ChannelArguments args = ChannelArgs(max_message_bytes);
  if (!security.server_name.empty())
    args.SetSslTargetNameOverride(security.server_name);
  return grpc::CreateCustomChannel(target, grpc::SslCredentials(*ssl), args);
}

absl::Status ExplainConnectionFailure(const absl::Status& status,
                                      const std::string& target,
                                      const ChannelSecurity& security) {
  if (status.code() != absl::StatusCode::kUnavailable) return status;
  const absl::string_view m = status.message();
  const std::string& name =
      security.server_name.empty() ? target : security.server_name;
  std::string why;
  // (gRPC's texts from the TLS handshake and the host name check)
  if (absl::StrContains(m, "certificate verify failed")) {
    why = absl::StrCat("TLS: the certificate of ", target,
                       " does not verify against --tls_ca ", security.ca_file,
                       " (another CA issued it, or it expired)");
  } else if (absl::StrContains(m, "wrong version number")) {
    why = absl::StrCat("TLS: ", target,
                       " does not speak TLS (a plaintext listener, such as "
                       "the admin listener?); call it without --tls_ca");
  } else if (absl::StrContains(m, "not in peer certificate")) {
    why =
        absl::StrCat("TLS: the certificate of ", target, " does not name '",
                     name, "'; pass --tls_server_name with a name it carries");
  } else if (absl::StrContains(m, "handshake") ||
             absl::StrContains(m, "Handshake")) {
    why = absl::StrCat("TLS: the handshake with ", target, " failed");
  } else if (absl::StrContains(m, "Socket closed") ||
             absl::StrContains(m, "Connection reset")) {
    // a server refusing a client certificate closes the connection after a
    // TLS 1.3 handshake; so does a TLS server read in plaintext
    if (!security.tls()) {
      why = absl::StrCat(target,
                         " closed the connection; if it serves TLS, pass "
                         "--tls_ca (and --tls_cert, --tls_key for mutual TLS)");
    } else if (security.cert_file.empty()) {
      why = absl::StrCat("TLS: ", target,
                         " closed the connection after the handshake, as a "
                         "server that requires a client certificate does; "
                         "pass --tls_cert and --tls_key");
    } else {
      why = absl::StrCat("TLS: ", target,
                         " closed the connection after the handshake, as a "
                         "server that refuses the client certificate ",
                         security.cert_file,
                         " does (issued by a CA it does not trust?)");
    }
  }
  if (why.empty()) return status;
  return absl::UnavailableError(absl::StrCat(why, " [", m, "]"));
}

VteClient::VteClient(std::shared_ptr<grpc::Channel> channel,
                     absl::Duration timeout)
    : channel_(std::move(channel)),
      stub_(v1::VteService::NewStub(channel_)),
      health_(grpc::health::v1::Health::NewStub(channel_)),
      timeout_(timeout) {}

VteClient::VteClient(std::shared_ptr<grpc::Channel> channel,
                     absl::Duration timeout, std::string target,
                     ChannelSecurity security)
    : VteClient(std::move(channel), timeout) {
  explain_failures_ = true;
  target_ = std::move(target);
  security_ = std::move(security);
}

absl::StatusOr<VteClient> VteClient::Connect(const std::string& target,
                                             const ChannelSecurity& security,
                                             absl::Duration timeout) {
  auto channel = MakeChannel(target, security);
  if (!channel.ok()) return channel.status();
  return VteClient(*std::move(channel), timeout, target, security);
}

template <typename Response, typename Call>
absl::StatusOr<Response> VteClient::Unary(Call&& call) const {
  Response response;
  grpc::Status status = call(&response);
  if (status.ok()) return response;
  absl::Status s = serving::FromGrpcStatus(status);
  if (explain_failures_) s = ExplainConnectionFailure(s, target_, security_);
  return s;
}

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
