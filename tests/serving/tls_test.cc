// Transport security and admin authorization of the real server program
// (vte-server-test): TLS and mutual TLS on the data plane with certificates
// made by the openssl command at test time, certificate rotation without a
// restart, and who may call ReloadModels (the admin listener, admin
// identities over mutual TLS, nobody else).
#include <grpc/grpc_security_constants.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <filesystem>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/serving/end_to_end_fixture.h"
#include "tests/serving/test_certificates.h"
#include "tests/test_util/wait_until.h"
#include "vte/serving/grpc_status.h"

namespace vte::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;
using Code = absl::StatusCode;

std::string Quoted(const std::string& s) { return absl::StrCat("\"", s, "\""); }

class TlsTest : public EndToEndTest {
 protected:
  void SetUp() override {
    EndToEndTest::SetUp();
    WriteRepository({SpecFor("hopper", 1)});
    pki_ = dir_ + "/pki";
    tls_dir_ = dir_ + "/tls";
    std::filesystem::create_directories(tls_dir_);
    ca_ = Must(CreateTestCa(pki_, "vte-test-ca"));
    other_ca_ = Must(CreateTestCa(pki_, "other-ca"));
    server_cert_ = Issue(ca_, "server", "/O=vte/CN=vte-server-1",
                         "DNS:localhost,IP:127.0.0.1");
    client_cert_ =
        Issue(ca_, "client", "/O=vte/CN=embedder", "URI:spiffe://vte/embedder");
    // the Kubernetes Secret's file names
    Install(server_cert_);
    ASSERT_THAT(
        WriteFileAtomically(tls_dir_ + "/ca.crt", *ReadFile(ca_.cert_file)),
        IsOk());
  }

  template <typename T>
  T Must(absl::StatusOr<T> v) {
    EXPECT_THAT(v, IsOk());
    return v.ok() ? *std::move(v) : T();
  }

  CertificateFiles Issue(const CertificateFiles& ca, const std::string& name,
                         const std::string& subject,
                         const std::string& alt_names, bool expired = false) {
    return Must(
        IssueCertificate(ca, pki_, name, {subject, alt_names, expired}));
  }

  // The server's tls.crt and tls.key become `cert`'s (key first, each file
  // replaced atomically).
  void Install(const CertificateFiles& cert) {
    ASSERT_THAT(
        WriteFileAtomically(tls_dir_ + "/tls.key", *ReadFile(cert.key_file)),
        IsOk());
    ASSERT_THAT(
        WriteFileAtomically(tls_dir_ + "/tls.crt", *ReadFile(cert.cert_file)),
        IsOk());
  }

  // Mutual TLS from the files in tls_dir_.
  std::string TlsBlock() const {
    return absl::StrCat("tls {\n  cert_file: ", Quoted(tls_dir_ + "/tls.crt"),
                        "\n  key_file: ", Quoted(tls_dir_ + "/tls.key"),
                        "\n  client_ca_file: ", Quoted(tls_dir_ + "/ca.crt"),
                        "\n  require_client_cert: true\n}\n");
  }

  absl::StatusOr<std::unique_ptr<ServerProcess>> TryStart(
      const std::string& extra) {
    return ServerProcess::Start(
        dir_, absl::StrCat("model_repository: ", Quoted(repo_),
                           "\npoll_interval_seconds: 0\n", extra));
  }
  void Start(const std::string& extra) {
    auto server = TryStart(extra);
    ASSERT_THAT(server, IsOk());
    server_ = *std::move(server);
  }

  client::ChannelSecurity Security(const CertificateFiles* cert,
                                   const CertificateFiles& ca) const {
    client::ChannelSecurity s;
    s.ca_file = ca.cert_file;
    if (cert != nullptr) {
      s.cert_file = cert->cert_file;
      s.key_file = cert->key_file;
    }
    return s;
  }
  client::VteClient Connect(const client::ChannelSecurity& security) {
    auto c = client::VteClient::Connect(server_->address(), security,
                                        absl::Seconds(20));
    EXPECT_THAT(c, IsOk());
    return *std::move(c);
  }

  // The subject of the certificate the server presents to a new connection
  // (a channel with its own subchannel pool never reuses one).
  absl::StatusOr<std::string> PresentedSubject(const CertificateFiles& client) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = *ReadFile(ca_.cert_file);
    ssl.pem_cert_chain = *ReadFile(client.cert_file);
    ssl.pem_private_key = *ReadFile(client.key_file);
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    auto channel = grpc::CreateCustomChannel(server_->address(),
                                             grpc::SslCredentials(ssl), args);
    auto health = grpc::health::v1::Health::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
    grpc::health::v1::HealthCheckResponse response;
    grpc::Status status = health->Check(
        &context, grpc::health::v1::HealthCheckRequest(), &response);
    if (!status.ok()) return serving::FromGrpcStatus(status);
    auto subject = context.auth_context()->FindPropertyValues(
        GRPC_X509_SUBJECT_PROPERTY_NAME);
    if (subject.empty()) return absl::NotFoundError("no x509_subject");
    return std::string(subject[0].data(), subject[0].size());
  }

  std::string Metrics() {
    auto text = HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_THAT(text, IsOk());
    return text.value_or("");
  }

  std::string pki_, tls_dir_;
  CertificateFiles ca_, other_ca_, server_cert_, client_cert_;
};

TEST_F(TlsTest, MutualTlsServesAClientWhoseCertificateTheCaIssued) {
  Start(TlsBlock());
  EXPECT_THAT(server_->Log(), HasSubstr("tls=mtls"));
  client::VteClient c = Connect(Security(&client_cert_, ca_));
  auto list = c.ListModels();
  ASSERT_THAT(list, IsOk());
  ASSERT_EQ(list->models_size(), 1);
  EXPECT_THAT(c.Health(), IsOk());
  // the server's certificate names localhost too
  client::ChannelSecurity by_name = Security(&client_cert_, ca_);
  by_name.server_name = "localhost";
  EXPECT_THAT(Connect(by_name).ListModels(), IsOk());
  // and every vte-client subcommand takes the --tls_* flags
  CommandResult r = RunCommand(
      {ClientBinary(), "models", "--server", server_->address(), "--tls_ca",
       ca_.cert_file, "--tls_cert", client_cert_.cert_file, "--tls_key",
       client_cert_.key_file, "--tls_server_name", "localhost"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("hopper"));
}

TEST_F(TlsTest, ClientsWithoutAVerifiedCertificateAreRefused) {
  Start(TlsBlock());
  // TLS without a client certificate
  EXPECT_THAT(Connect(Security(nullptr, ca_)).ListModels(),
              StatusIs(Code::kUnavailable,
                       "requires a client certificate does; pass --tls_cert"));
  // plaintext
  EXPECT_THAT(Connect({}).ListModels(),
              StatusIs(Code::kUnavailable, "if it serves TLS, pass --tls_ca"));
  // a certificate another CA issued
  const CertificateFiles stranger = Issue(
      other_ca_, "stranger", "/O=vte/CN=embedder", "URI:spiffe://vte/embedder");
  EXPECT_THAT(Connect(Security(&stranger, ca_)).ListModels(),
              StatusIs(Code::kUnavailable,
                       "refuses the client certificate " + stranger.cert_file));
  // the client trusts another CA than the one that issued the server's
  EXPECT_THAT(Connect(Security(&client_cert_, other_ca_)).ListModels(),
              StatusIs(Code::kUnavailable, "does not verify against --tls_ca " +
                                               other_ca_.cert_file));
  // the vte-client program says TLS too
  CommandResult r =
      RunCommand({ClientBinary(), "models", "--server", server_->address(),
                  "--tls_ca", ca_.cert_file, "--timeout", "20"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("TLS: "));
  // and the server kept serving the one it trusts
  EXPECT_THAT(Connect(Security(&client_cert_, ca_)).ListModels(), IsOk());
}

TEST_F(TlsTest, AnExpiredClientCertificateIsRefusedWithAMessage) {
  Start(TlsBlock());
  const CertificateFiles expired =
      Issue(ca_, "expired", "/O=vte/CN=embedder", "URI:spiffe://vte/embedder",
            /*expired=*/true);
  // vte-client checks its own certificate before it connects
  CommandResult r =
      RunCommand({ClientBinary(), "health", "--server", server_->address(),
                  "--tls_ca", ca_.cert_file, "--tls_cert", expired.cert_file,
                  "--tls_key", expired.key_file});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, AllOf(HasSubstr("--tls_cert: " + expired.cert_file),
                           HasSubstr("expired at")));
  // presented anyway, the server refuses it at the handshake
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = *ReadFile(ca_.cert_file);
  ssl.pem_cert_chain = *ReadFile(expired.cert_file);
  ssl.pem_private_key = *ReadFile(expired.key_file);
  client::VteClient c(
      grpc::CreateChannel(server_->address(), grpc::SslCredentials(ssl)),
      absl::Seconds(20), server_->address(), Security(&expired, ca_));
  EXPECT_THAT(c.ListModels(),
              StatusIs(Code::kUnavailable,
                       "TLS: " + server_->address() +
                           " closed the connection after the handshake"));
}

TEST_F(TlsTest, StartUpNamesTheTlsFieldAndFileThatDoNotCheckOut) {
  // a key that belongs to another certificate
  ASSERT_THAT(WriteFileAtomically(tls_dir_ + "/tls.key",
                                  *ReadFile(client_cert_.key_file)),
              IsOk());
  auto server = TryStart(TlsBlock());
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(),
              HasSubstr("tls.key_file: " + tls_dir_ +
                        "/tls.key: is not the private key of the certificate "
                        "in tls.cert_file"));
  // an expired server certificate
  Install(Issue(ca_, "expired-server", "/O=vte/CN=vte-server", "DNS:localhost",
                /*expired=*/true));
  server = TryStart(TlsBlock());
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(),
              AllOf(HasSubstr("tls.cert_file: " + tls_dir_ + "/tls.crt: "),
                    HasSubstr("expired at")));
  // a missing client CA
  Install(server_cert_);
  server = TryStart(absl::StrCat(
      "tls {\n  cert_file: ", Quoted(tls_dir_ + "/tls.crt"),
      "\n  key_file: ", Quoted(tls_dir_ + "/tls.key"),
      "\n  client_ca_file: ", Quoted(tls_dir_ + "/missing.crt"), "\n}\n"));
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(),
              HasSubstr("tls.client_ca_file: cannot open " + tls_dir_ +
                        "/missing.crt"));
  // not PEM at all
  ASSERT_THAT(WriteFileAtomically(tls_dir_ + "/tls.crt", "not a certificate"),
              IsOk());
  server = TryStart(TlsBlock());
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(),
              HasSubstr("tls.cert_file: " + tls_dir_ +
                        "/tls.crt: holds no PEM certificate"));
}

TEST_F(TlsTest, RotatedCertificatesArePickedUpAndBadOnesAreNot) {
  Start(TlsBlock());
  EXPECT_THAT(PresentedSubject(client_cert_), IsOk());
  EXPECT_EQ(PresentedSubject(client_cert_).value_or(""),
            "CN=vte-server-1,O=vte");
  // a connection opened before the rotation
  client::VteClient before = Connect(Security(&client_cert_, ca_));
  ASSERT_THAT(before.ListModels(), IsOk());

  // not one of these replaces the certificate in use
  const CertificateFiles next = Issue(ca_, "server-2", "/O=vte/CN=vte-server-2",
                                      "DNS:localhost,IP:127.0.0.1");
  const CertificateFiles expired =
      Issue(ca_, "server-expired", "/O=vte/CN=vte-server-expired",
            "DNS:localhost,IP:127.0.0.1", /*expired=*/true);
  struct Bad {
    std::string key, cert, reason;
  };
  const std::vector<Bad> bad = {
      {*ReadFile(next.key_file), "garbage", "holds no PEM certificate"},
      {*ReadFile(server_cert_.key_file), *ReadFile(next.cert_file),
       "is not the private key"},
      {*ReadFile(expired.key_file), *ReadFile(expired.cert_file), "expired at"},
  };
  for (const Bad& b : bad) {
    ASSERT_THAT(WriteFileAtomically(tls_dir_ + "/tls.key", b.key), IsOk());
    ASSERT_THAT(WriteFileAtomically(tls_dir_ + "/tls.crt", b.cert), IsOk());
    // (each new connection looks at the files)
    EXPECT_TRUE(WaitUntil(
        [&] {
          return PresentedSubject(client_cert_).ok() &&
                 absl::StrContains(server_->Log(), b.reason);
        },
        absl::Seconds(30)))
        << b.reason << "\n"
        << server_->Log();
    EXPECT_EQ(PresentedSubject(client_cert_).value_or(""),
              "CN=vte-server-1,O=vte");
  }
  EXPECT_THAT(server_->Log(), HasSubstr("event=tls_reload_rejected"));

  Install(next);
  EXPECT_TRUE(WaitUntil(
      [&] {
        return PresentedSubject(client_cert_).value_or("") ==
               "CN=vte-server-2,O=vte";
      },
      absl::Seconds(30)))
      << server_->Log();
  EXPECT_THAT(
      server_->Log(),
      HasSubstr("event=tls_reloaded subject=\"CN=vte-server-2,O=vte\""));
  // the connection from before keeps working
  EXPECT_THAT(before.ListModels(), IsOk());
}

TEST_F(TlsTest, ReloadModelsIsAnsweredOnlyOnTheAdminListenerOrToAdminIds) {
  const CertificateFiles ops =
      Issue(ca_, "ops", "/O=vte/CN=ops", "DNS:ops.vte.internal");
  const CertificateFiles robot =
      Issue(ca_, "robot", "/O=vte/CN=robot", "URI:spiffe://vte/robot");
  Start(TlsBlock() +
        "admin_identities: \"CN=ops,O=vte\"\n"
        "admin_identities: \"spiffe://vte/robot\"\n");

  // the data plane without an admin identity
  auto denied = Connect(Security(&client_cert_, ca_)).ReloadModels();
  EXPECT_THAT(denied, StatusIs(Code::kPermissionDenied,
                               "ReloadModels is an admin RPC"));
  EXPECT_THAT(denied.status().message(),
              AllOf(HasSubstr("admin_address 127.0.0.1:"),
                    HasSubstr("subject 'CN=embedder,O=vte'"),
                    HasSubstr("spiffe://vte/embedder")));
  EXPECT_THAT(Metrics(), HasSubstr("vte_requests_total{code=\"PERMISSION_"
                                   "DENIED\",method=\"ReloadModels\""));
  EXPECT_THAT(server_->Log(), AllOf(HasSubstr("method=ReloadModels"),
                                    HasSubstr("code=PERMISSION_DENIED")));
  // everything else stays open to that client
  EXPECT_THAT(Connect(Security(&client_cert_, ca_)).ListModels(), IsOk());

  // the admin listener (plaintext, loopback)
  client::VteClient admin(client::MakeChannel(server_->admin_address()),
                          absl::Seconds(30));
  EXPECT_THAT(admin.ReloadModels(), IsOk());
  CommandResult r = RunCommand(
      {ClientBinary(), "reload", "--server", server_->admin_address()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("no changes"));

  // admin identities over mutual TLS: by subject and by subjectAltName
  EXPECT_THAT(Connect(Security(&ops, ca_)).ReloadModels(), IsOk());
  EXPECT_THAT(Connect(Security(&robot, ca_)).ReloadModels(), IsOk());
  r = RunCommand({ClientBinary(), "reload", "--server", server_->address(),
                  "--tls_ca", ca_.cert_file, "--tls_cert", ops.cert_file,
                  "--tls_key", ops.key_file});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(Metrics(), HasSubstr("vte_requests_total{code=\"OK\",method="
                                   "\"ReloadModels\",model=\"_none\"} 5"));
}

TEST_F(TlsTest,
       PlaintextDataPlaneRefusesReloadModelsAndAUnixAdminSocketTakesIt) {
  const std::string socket = dir_ + "/admin.sock";
  Start("admin_address: " + Quoted("unix:" + socket) + "\n");
  EXPECT_EQ(server_->admin_port(), 0);
  client::VteClient data(client::MakeChannel(server_->address()),
                         absl::Seconds(30));
  EXPECT_THAT(data.ReloadModels(), StatusIs(Code::kPermissionDenied,
                                            "this call came over plaintext"));
  EXPECT_THAT(data.ListModels(), IsOk());
  client::VteClient admin(client::MakeChannel("unix:" + socket),
                          absl::Seconds(30));
  EXPECT_THAT(admin.ReloadModels(), IsOk());
  // the admin listener speaks plaintext: a TLS client is told so
  client::ChannelSecurity tls = Security(&client_cert_, ca_);
  tls.server_name = "localhost";
  auto over_tls =
      client::VteClient::Connect("unix:" + socket, tls, absl::Seconds(20));
  ASSERT_THAT(over_tls, IsOk());
  EXPECT_THAT(over_tls->ListModels(),
              StatusIs(Code::kUnavailable, "does not speak TLS"));
}

TEST_F(TlsTest, WithoutAnAdminListenerSighupStillReloads) {
  Start("admin_address: \"none\"\n");
  EXPECT_EQ(server_->admin_port(), 0);
  client::VteClient data(client::MakeChannel(server_->address()),
                         absl::Seconds(30));
  EXPECT_THAT(data.ReloadModels(),
              StatusIs(Code::kPermissionDenied, "admin_address \"none\""));
  ASSERT_THAT(PublishTestBundle(repo_ + "/hopper", SpecFor("hopper", 2)),
              IsOk());
  server_->Signal(SIGHUP);
  EXPECT_TRUE(WaitUntil(
      [&] {
        auto m = data.GetModelMetadata("hopper");
        return m.ok() && m->model_spec().version() == 2;
      },
      absl::Seconds(30)))
      << server_->Log();
  EXPECT_THAT(server_->Log(), Not(HasSubstr("code=INTERNAL")));
}

}  // namespace
}  // namespace vte::testing
