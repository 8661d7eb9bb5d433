// The credentials of vte-server's two gRPC listeners.
//
// Data plane (listen_address): plaintext without a tls block; otherwise TLS
// whose certificate, key and client CA come from a TlsCertificateReloader
// that gRPC asks on every new connection (gRPC's SSL certificate-config
// fetcher), so a rotated certificate is presented from the next handshake
// on and a bad one never replaces a good one: gRPC builds the new TLS
// context only from material that already checked out, and keeps its
// current context if building fails. (gRPC's FileWatcherCertificateProvider
// with TlsServerCredentials would re-read the files too, but 1.51 releases
// the working TLS context before it builds one from the new files, so an
// invalid file leaves the listener without one.) Client certificates:
// asked for and verified against tls.client_ca_file when it is set,
// required with tls.require_client_cert.
//
// Admin listener (admin_address): gRPC local credentials (loopback TCP, or
// a Unix socket for "unix:PATH"). They refuse non-local peers, speak
// plaintext, and mark each call's AuthContext with transport_security_type
// "local", which is how admin_authorization.h recognises the listener.
#ifndef VTE_SERVING_SERVER_CREDENTIALS_H_
#define VTE_SERVING_SERVER_CREDENTIALS_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "vte/serving/clock.h"
#include "vte/v1/server_config.pb.h"

namespace vte::serving {

// The data-plane credentials for `config` (its tls block). Reads and checks
// the TLS files now: an error names the field and the file. Add the
// returned credentials to one listening port only, and keep them until the
// grpc::Server is destroyed (gRPC calls back into them for each connection).
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> DataPlaneCredentials(
    const v1::ServerConfig& config, const Clock* clock = Clock::Real());

// The admin listener's credentials for `admin_address` (not "none").
std::shared_ptr<grpc::ServerCredentials> AdminCredentials(
    const std::string& admin_address);

}  // namespace vte::serving

#endif  // VTE_SERVING_SERVER_CREDENTIALS_H_
