// /metrics over HTTPS (ServerConfig.metrics_tls): curl trusting the CA
// scrapes it, plain HTTP and a client trusting another CA do not get the
// metrics, and a rotated certificate is served without a restart. The
// certificates are made at test time (test_certificates.h); curl is
// Debian's (scripts/install-deps.sh).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <prometheus/counter.h>

#include <filesystem>
#include <string>

#include "absl/strings/str_cat.h"
#include "tests/serving/test_certificates.h"
#include "tests/test_util/server_process.h"
#include "tests/test_util/status_matchers.h"
#include "tests/test_util/wait_until.h"
#include "vte/serving/metrics_http_server.h"
#include "vte/serving/server_config.h"
#include "vte/serving/tls_certificate_reloader.h"
#include "vte/util/file_util.h"

namespace vte::serving {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using vte::testing::CertificateFiles;
using vte::testing::CreateTestCa;
using ::vte::testing::IsOk;
using vte::testing::IssueCertificate;

constexpr char kCurl[] = "/usr/bin/curl";  // Debian's curl
using ::vte::testing::StatusIs;

class MetricsTlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = vte::testing::FreshTestDir();
    auto ca = CreateTestCa(dir_, "metrics-ca");
    ASSERT_THAT(ca, IsOk());
    ca_ = *ca;
    auto leaf = IssueCertificate(ca_, dir_, "metrics");
    ASSERT_THAT(leaf, IsOk());
    leaf_ = *leaf;
    registry_ = std::make_shared<prometheus::Registry>();
    prometheus::BuildCounter()
        .Name("vte_test_scrapes_total")
        .Help("a counter")
        .Register(*registry_)
        .Add({})
        .Increment(3);
  }

  // curl's stdout, or "" (with the exit code in *code).
  std::string Curl(const std::string& url, const std::string& ca_file,
                   int* code = nullptr) {
    std::vector<std::string> argv = {kCurl, "-sS", "--max-time", "10"};
    if (!ca_file.empty()) argv.insert(argv.end(), {"--cacert", ca_file});
    argv.push_back(url);
    const auto r = vte::testing::RunCommand(argv, absl::Seconds(20));
    if (code != nullptr) *code = r.exit_code;
    if (r.exit_code != 0) last_error_ = r.err;
    return r.exit_code == 0 ? r.out : "";
  }
  std::string Https(int port) {
    return absl::StrCat("https://localhost:", port, "/metrics");
  }

  std::string dir_;
  std::string last_error_;  // curl's stderr when it failed
  CertificateFiles ca_, leaf_;
  std::shared_ptr<prometheus::Registry> registry_;
};

TEST_F(MetricsTlsTest, ScrapesOverHttpsWithTheCaAndNotOtherwise) {
  if (!FileExists(kCurl)) GTEST_SKIP() << "needs " << kCurl;
  v1::TlsConfig tls;
  tls.set_cert_file(leaf_.cert_file);
  tls.set_key_file(leaf_.key_file);
  auto reloader =
      TlsCertificateReloader::Create(tls, Clock::Real(), "metrics_tls");
  ASSERT_THAT(reloader, IsOk());
  auto server = MetricsHttpServer::Start("127.0.0.1:0", registry_,
                                         MetricsHttpServer::Limits(),
                                         *std::move(reloader));
  ASSERT_THAT(server, IsOk());
  const int port = (*server)->port();
  EXPECT_THAT(Curl(Https(port), ca_.cert_file),
              HasSubstr("vte_test_scrapes_total 3"))
      << last_error_;
  int code = 0;
  // not trusted without the CA, and no plaintext answer
  EXPECT_EQ(Curl(Https(port), "", &code), "");
  EXPECT_NE(code, 0);
  EXPECT_THAT(
      Curl(absl::StrCat("http://localhost:", port, "/metrics"), "", &code),
      Not(HasSubstr("vte_test_scrapes_total")));
}

TEST_F(MetricsTlsTest, ARotatedCertificateIsServedWithoutARestart) {
  if (!FileExists(kCurl)) GTEST_SKIP() << "needs " << kCurl;
  // the served files: copies the test overwrites
  const std::string cert = dir_ + "/served.crt", key = dir_ + "/served.key";
  std::filesystem::copy_file(leaf_.cert_file, cert);
  std::filesystem::copy_file(leaf_.key_file, key);
  v1::TlsConfig tls;
  tls.set_cert_file(cert);
  tls.set_key_file(key);
  auto reloader =
      TlsCertificateReloader::Create(tls, Clock::Real(), "metrics_tls");
  ASSERT_THAT(reloader, IsOk());
  MetricsHttpServer::Limits limits;
  limits.tls_refresh = absl::Milliseconds(50);
  auto server = MetricsHttpServer::Start("127.0.0.1:0", registry_, limits,
                                         *std::move(reloader));
  ASSERT_THAT(server, IsOk());
  const int port = (*server)->port();
  ASSERT_THAT(Curl(Https(port), ca_.cert_file), HasSubstr("vte_test_scrapes"));
  EXPECT_EQ((*server)->tls_generation(), 1);

  // a certificate of another CA replaces it on the same port
  auto other_ca = CreateTestCa(dir_, "other-ca");
  ASSERT_THAT(other_ca, IsOk());
  auto renewed = IssueCertificate(*other_ca, dir_, "renewed");
  ASSERT_THAT(renewed, IsOk());
  ASSERT_THAT(WriteFileAtomically(key, *ReadFile(renewed->key_file)), IsOk());
  ASSERT_THAT(WriteFileAtomically(cert, *ReadFile(renewed->cert_file)), IsOk());
  EXPECT_TRUE(vte::testing::WaitUntil(
      [&] { return (*server)->tls_generation() == 2; }, absl::Seconds(10)));
  EXPECT_THAT(Curl(Https(port), other_ca->cert_file),
              HasSubstr("vte_test_scrapes_total 3"));
  EXPECT_EQ(Curl(Https(port), ca_.cert_file), "");
}

TEST_F(MetricsTlsTest, AFileThatDoesNotCheckOutIsNamedWithItsBlock) {
  v1::TlsConfig tls;
  tls.set_cert_file(dir_ + "/missing.crt");
  tls.set_key_file(leaf_.key_file);
  auto reloader =
      TlsCertificateReloader::Create(tls, Clock::Real(), "metrics_tls");
  ASSERT_FALSE(reloader.ok());
  const std::string message(reloader.status().message());
  EXPECT_THAT(message, HasSubstr("metrics_tls.cert_file: "));
  EXPECT_THAT(message, HasSubstr(dir_ + "/missing.crt"));
}

TEST(MetricsTlsConfigTest, FieldsThatDoNotGoTogetherAreNamed) {
  v1::ServerConfig c = WithDefaults({});
  c.set_admin_address("none");
  EXPECT_THAT(ValidateServerConfig(c), IsOk());
  c.mutable_metrics_tls()->set_cert_file("/x.crt");
  EXPECT_THAT(
      ValidateServerConfig(c),
      StatusIs(absl::StatusCode::kInvalidArgument, "metrics_tls.key_file"));
  c.mutable_metrics_tls()->set_key_file("/x.key");
  c.mutable_metrics_tls()->set_client_ca_file("/ca.crt");
  EXPECT_THAT(ValidateServerConfig(c),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "metrics_tls.client_ca_file"));
  c.mutable_metrics_tls()->clear_client_ca_file();
  EXPECT_THAT(ValidateServerConfig(c), IsOk());
  c.set_metrics_address("none");
  EXPECT_THAT(ValidateServerConfig(c),
              StatusIs(absl::StatusCode::kInvalidArgument, "metrics_address"));
}

}  // namespace
}  // namespace vte::serving
