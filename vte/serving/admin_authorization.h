// Who may call the admin RPCs (rpc.h IsAdminRpc: ReloadModels):
//   - a caller on the admin listener (admin_address): its connections carry
//     transport_security_type "local" (server_credentials.h), which no
//     data-plane connection does;
//   - a caller on the data plane over TLS whose client certificate, verified
//     against tls.client_ca_file, has a subject or a subjectAltName listed in
//     admin_identities.
// Everyone else gets PERMISSION_DENIED naming the rule and what the caller
// presented, so that an operator can tell which identity to list.
//
// Immutable after construction; safe from any thread.
#ifndef VTE_SERVING_ADMIN_AUTHORIZATION_H_
#define VTE_SERVING_ADMIN_AUTHORIZATION_H_

#include <grpcpp/security/auth_context.h>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "vte/v1/server_config.pb.h"

namespace vte::serving {

// What a call's connection says about its peer (from gRPC's AuthContext).
struct PeerIdentity {
  // transport_security_type: "local" (admin listener), "ssl" (TLS), ""
  // (plaintext).
  std::string transport;
  // The verified client certificate's subject (RFC 2253) and
  // subjectAltName values; empty without a client certificate.
  std::string subject;
  std::vector<std::string> alt_names;
};

// The identity of `context`'s peer; null (a plaintext call) gives an empty
// one.
PeerIdentity PeerIdentityOf(const grpc::AuthContext* context);

class AdminPolicy {
 public:
  // Reads admin_address and admin_identities of `config`.
  explicit AdminPolicy(const v1::ServerConfig& config);

  // OK if `peer` may call the admin RPC `method`, else PERMISSION_DENIED.
  absl::Status Authorize(absl::string_view method,
                         const PeerIdentity& peer) const;

 private:
  std::string admin_address_;  // "none" when there is no admin listener
  std::vector<std::string> identities_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_ADMIN_AUTHORIZATION_H_
