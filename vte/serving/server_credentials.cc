#include "vte/serving/server_credentials.h"

#include <grpc/grpc.h>
#include <grpc/grpc_security.h>

#include <atomic>
#include <utility>

#include "absl/strings/match.h"
#include "vte/serving/tls_certificate_reloader.h"

namespace vte::serving {
namespace {

struct CoreCredentialsRelease {
  void operator()(grpc_server_credentials* c) const {
    grpc_server_credentials_release(c);
  }
};

grpc_ssl_client_certificate_request_type ClientCertificateRequest(
    const v1::TlsConfig& tls) {
  if (tls.client_ca_file().empty())
    return GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE;
  return tls.require_client_cert()
             ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
             : GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY;
}

// gRPC's SSL server credentials with a certificate-config fetcher that asks
// the reloader. grpc::ServerCredentials has no public way to wrap core
// credentials, so this subclass adds its port itself, as gRPC's own secure
// credentials do (grpc_server_add_http2_port).
class ReloadingTlsCredentials final : public grpc::ServerCredentials {
 public:
  ReloadingTlsCredentials(std::unique_ptr<TlsCertificateReloader> reloader,
                          grpc_ssl_client_certificate_request_type request)
      : reloader_(std::move(reloader)) {
    grpc_ssl_server_credentials_options* options =
        grpc_ssl_server_credentials_create_options_using_config_fetcher(
            request, &ReloadingTlsCredentials::Fetch, this);
    // (takes ownership of options)
    core_.reset(grpc_ssl_server_credentials_create_with_options(options));
  }

  // No call credentials are checked on this listener.
  void SetAuthMetadataProcessor(
      const std::shared_ptr<grpc::AuthMetadataProcessor>&) override {}

 private:
  int AddPortToServer(const std::string& addr, grpc_server* server) override {
    return grpc_server_add_http2_port(server, addr.c_str(), core_.get());
  }

  // gRPC calls this once when the port is added and then before each
  // handshake; it takes ownership of *config.
  static grpc_ssl_certificate_config_reload_status Fetch(
      void* self, grpc_ssl_server_certificate_config** config) {
    auto* c = static_cast<ReloadingTlsCredentials*>(self);
    std::shared_ptr<const TlsCertificateReloader::Material> m =
        c->reloader_->Refresh();
    if (c->served_generation_.exchange(m->generation) == m->generation) {
      return GRPC_SSL_CERTIFICATE_CONFIG_RELOAD_UNCHANGED;
    }
    grpc_ssl_pem_key_cert_pair pair = {m->identity.private_key.c_str(),
                                       m->identity.cert_chain.c_str()};
    // (copies the strings)
    *config = grpc_ssl_server_certificate_config_create(
        m->client_ca.empty() ? nullptr : m->client_ca.c_str(), &pair, 1);
    return GRPC_SSL_CERTIFICATE_CONFIG_RELOAD_NEW;
  }

  std::unique_ptr<TlsCertificateReloader> reloader_;
  std::atomic<int64_t> served_generation_{0};
  std::unique_ptr<grpc_server_credentials, CoreCredentialsRelease> core_;
};

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> DataPlaneCredentials(
    const v1::ServerConfig& config, const Clock* clock) {
  const v1::TlsConfig& tls = config.tls();
  if (tls.cert_file().empty()) return grpc::InsecureServerCredentials();
  auto reloader = TlsCertificateReloader::Create(tls, clock);
  if (!reloader.ok()) return reloader.status();
  return std::make_shared<ReloadingTlsCredentials>(
      *std::move(reloader), ClientCertificateRequest(tls));
}

std::shared_ptr<grpc::ServerCredentials> AdminCredentials(
    const std::string& admin_address) {
  return grpc::experimental::LocalServerCredentials(
      absl::StartsWith(admin_address, "unix:") ? UDS : LOCAL_TCP);
}

}  // namespace vte::serving
