// The admin rule: the admin listener, or a listed identity over TLS.
#include "vte/serving/admin_authorization.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_util/status_matchers.h"
#include "vte/serving/server_config.h"

namespace vte::serving {
namespace {

using ::vte::testing::IsOk;
using ::vte::testing::StatusIs;
using Code = absl::StatusCode;

v1::ServerConfig Config() {
  v1::ServerConfig c = WithDefaults({});
  c.add_admin_identities("CN=ops,O=vte");
  c.add_admin_identities("spiffe://vte/robot");
  return c;
}

PeerIdentity Tls(std::string subject, std::vector<std::string> alt_names) {
  return {"ssl", std::move(subject), std::move(alt_names)};
}

TEST(AdminPolicyTest, TheAdminListenerAndListedIdentitiesMayCall) {
  const AdminPolicy policy(Config());
  EXPECT_THAT(policy.Authorize("ReloadModels", {"local", "", {}}), IsOk());
  EXPECT_THAT(policy.Authorize("ReloadModels", Tls("CN=ops,O=vte", {})),
              IsOk());
  EXPECT_THAT(
      policy.Authorize("ReloadModels", Tls("CN=robot", {"spiffe://vte/robot"})),
      IsOk());
}

TEST(AdminPolicyTest, EveryoneElseIsDeniedWithTheRuleAndWhatTheyPresented) {
  const AdminPolicy policy(Config());
  auto plaintext = policy.Authorize("ReloadModels", {});
  EXPECT_THAT(plaintext,
              StatusIs(Code::kPermissionDenied,
                       "ReloadModels is an admin RPC, answered only on the "
                       "admin listener (admin_address 127.0.0.1:8502) or over "
                       "mutual TLS for a client certificate listed in "
                       "admin_identities; this call came over plaintext"));
  EXPECT_THAT(policy.Authorize("ReloadModels", Tls("", {})),
              StatusIs(Code::kPermissionDenied,
                       "came over TLS without a client certificate"));
  EXPECT_THAT(
      policy.Authorize("ReloadModels",
                       Tls("CN=embedder,O=vte", {"spiffe://vte/embedder"})),
      StatusIs(Code::kPermissionDenied,
               "subject 'CN=embedder,O=vte', subjectAltName "
               "[spiffe://vte/embedder], which admin_identities does not "
               "list"));
  // a listed name counts only from a certificate TLS verified
  EXPECT_THAT(
      policy.Authorize("ReloadModels", {"insecure", "CN=ops,O=vte", {}}),
      StatusIs(Code::kPermissionDenied, "admin RPC"));
  // without an admin listener and identities, nobody may
  v1::ServerConfig none = WithDefaults({});
  none.set_admin_address("none");
  EXPECT_THAT(
      AdminPolicy(none).Authorize("ReloadModels", Tls("CN=ops,O=vte", {})),
      StatusIs(Code::kPermissionDenied,
               "admin_address \"none\" disables, or over mutual TLS for a "
               "client certificate listed in admin_identities (none are "
               "listed)"));
}

}  // namespace
}  // namespace vte::serving
