#include "vte/serving/admin_authorization.h"

#include <grpc/grpc_security_constants.h>

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace vte::serving {
namespace {

// The local credentials' transport_security_type (gRPC core's
// GRPC_LOCAL_TRANSPORT_SECURITY_TYPE, not in the public headers).
constexpr absl::string_view kLocalTransport = "local";
constexpr absl::string_view kTlsTransport = GRPC_SSL_TRANSPORT_SECURITY_TYPE;

std::string First(const grpc::AuthContext& context, const char* property) {
  std::vector<grpc::string_ref> values = context.FindPropertyValues(property);
  if (values.empty()) return "";
  return std::string(values[0].data(), values[0].size());
}

std::string Presented(const PeerIdentity& peer) {
  if (peer.transport == kTlsTransport) {
    if (peer.subject.empty() && peer.alt_names.empty())
      return "came over TLS without a client certificate";
    return absl::StrCat("came with the client certificate subject '",
                        peer.subject, "', subjectAltName [",
                        absl::StrJoin(peer.alt_names, ", "),
                        "], which admin_identities does not list");
  }
  if (peer.transport.empty()) return "came over plaintext";
  return absl::StrCat("came over ", peer.transport);
}

}  // namespace

PeerIdentity PeerIdentityOf(const grpc::AuthContext* context) {
  PeerIdentity peer;
  if (context == nullptr) return peer;
  peer.transport = First(*context, GRPC_TRANSPORT_SECURITY_TYPE_PROPERTY_NAME);
  // (gRPC reports "insecure" for plaintext connections in some versions)
  if (peer.transport == "insecure") peer.transport.clear();
  peer.subject = First(*context, GRPC_X509_SUBJECT_PROPERTY_NAME);
  for (const grpc::string_ref& v :
       context->FindPropertyValues(GRPC_X509_SAN_PROPERTY_NAME)) {
    peer.alt_names.emplace_back(v.data(), v.size());
  }
  return peer;
}

AdminPolicy::AdminPolicy(const v1::ServerConfig& config)
    : admin_address_(config.admin_address()),
      identities_(config.admin_identities().begin(),
                  config.admin_identities().end()) {}

absl::Status AdminPolicy::Authorize(absl::string_view method,
                                    const PeerIdentity& peer) const {
  if (peer.transport == kLocalTransport) return absl::OkStatus();
  auto listed = [&](const std::string& name) {
    return std::find(identities_.begin(), identities_.end(), name) !=
           identities_.end();
  };
  // identities count only from a client certificate TLS verified
  if (peer.transport == kTlsTransport &&
      ((!peer.subject.empty() && listed(peer.subject)) ||
       std::any_of(peer.alt_names.begin(), peer.alt_names.end(), listed))) {
    return absl::OkStatus();
  }
  const std::string where =
      admin_address_ == "none"
          ? "the admin listener, which admin_address \"none\" disables,"
          : absl::StrCat("the admin listener (admin_address ", admin_address_,
                         ")");
  return absl::PermissionDeniedError(
      absl::StrCat(method, " is an admin RPC, answered only on ", where,
                   " or over mutual TLS for a client certificate listed in "
                   "admin_identities",
                   identities_.empty() ? " (none are listed)" : "",
                   "; this call ", Presented(peer)));
}

}  // namespace vte::serving
