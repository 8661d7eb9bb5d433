// The TLS files' checks (tls_files.h) and their reloading
// (tls_certificate_reloader.h), over certificates the openssl command makes.
#include "vte/serving/tls_certificate_reloader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/serving/fake_clock.h"
#include "tests/serving/test_certificates.h"
#include "tests/test_util/server_process.h"
#include "tests/test_util/status_matchers.h"
#include "vte/serving/tls_files.h"
#include "vte/util/file_util.h"

namespace vte::serving {
namespace {

using ::vte::testing::CertificateFiles;
using ::vte::testing::IsOk;
using ::vte::testing::StatusIs;
using Code = absl::StatusCode;

class TlsFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::vte::testing::FreshTestDir();
    auto ca = ::vte::testing::CreateTestCa(dir_, "test-ca");
    ASSERT_THAT(ca, IsOk());
    ca_ = *ca;
    first_ = Issue("first", "/O=vte/CN=first");
    second_ = Issue("second", "/O=vte/CN=second");
    tls_.set_cert_file(dir_ + "/tls.crt");
    tls_.set_key_file(dir_ + "/tls.key");
    tls_.set_client_ca_file(dir_ + "/ca.crt");
    Install(first_);
    Put("ca.crt", *ReadFile(ca_.cert_file));
  }

  CertificateFiles Issue(const std::string& name, const std::string& subject,
                         bool expired = false) {
    auto c = ::vte::testing::IssueCertificate(
        ca_, dir_, name, {subject, "DNS:localhost", expired});
    EXPECT_THAT(c, IsOk());
    return c.value_or(CertificateFiles());
  }
  void Put(const std::string& name, const std::string& text) {
    ASSERT_THAT(WriteFileAtomically(dir_ + "/" + name, text), IsOk());
  }
  void Install(const CertificateFiles& c) {
    Put("tls.key", *ReadFile(c.key_file));
    Put("tls.crt", *ReadFile(c.cert_file));
  }
  PemSource Cert() const { return {"tls.cert_file", tls_.cert_file()}; }
  PemSource Key() const { return {"tls.key_file", tls_.key_file()}; }

  std::string dir_;
  CertificateFiles ca_, first_, second_;
  v1::TlsConfig tls_;
};

TEST_F(TlsFilesTest, AKeyPairReadsWithItsSubjectAndValidity) {
  auto key = ReadCertifiedKey(Cert(), Key());
  ASSERT_THAT(key, IsOk());
  EXPECT_EQ(key->subject, "CN=first,O=vte");
  EXPECT_EQ(key->cert_chain, *ReadFile(first_.cert_file));
  EXPECT_EQ(key->private_key, *ReadFile(first_.key_file));
  EXPECT_LT(key->not_before, key->not_after);
  EXPECT_THAT(CheckValidAt(*key, Cert(), key->not_before), IsOk());
  EXPECT_THAT(
      CheckValidAt(*key, Cert(), key->not_after + absl::Seconds(1)),
      StatusIs(Code::kInvalidArgument, "tls.cert_file: " + tls_.cert_file() +
                                           ": 'CN=first,O=vte' expired at "));
  EXPECT_THAT(CheckValidAt(*key, Cert(), key->not_before - absl::Seconds(1)),
              StatusIs(Code::kInvalidArgument, "is not valid before"));
  // a chain (leaf, then its CA) reads too
  Put("tls.crt", *ReadFile(first_.cert_file) + *ReadFile(ca_.cert_file));
  EXPECT_THAT(ReadCertifiedKey(Cert(), Key()), IsOk());
  EXPECT_THAT(ReadCertificateBundle({"tls.client_ca_file", dir_ + "/tls.crt"}),
              IsOk());
}

TEST_F(TlsFilesTest, EachProblemNamesTheFieldAndTheFile) {
  Put("tls.key", *ReadFile(second_.key_file));
  EXPECT_THAT(ReadCertifiedKey(Cert(), Key()),
              StatusIs(Code::kInvalidArgument,
                       "tls.key_file: " + tls_.key_file() +
                           ": is not the private key of the certificate in "
                           "tls.cert_file (" +
                           tls_.cert_file() + ")"));
  Put("tls.key",
      "-----BEGIN PRIVATE KEY-----\nAAAA\n-----END PRIVATE KEY-----\n");
  EXPECT_THAT(ReadCertifiedKey(Cert(), Key()),
              StatusIs(Code::kInvalidArgument,
                       "tls.key_file: " + tls_.key_file() +
                           ": holds no unencrypted PEM private key"));
  // an encrypted key does not prompt for a passphrase: it is refused
  ASSERT_EQ(::vte::testing::RunCommand({"/usr/bin/openssl", "pkey", "-in",
                                        first_.key_file, "-aes256", "-passout",
                                        "pass:secret", "-out", tls_.key_file()})
                .exit_code,
            0);
  EXPECT_THAT(
      ReadCertifiedKey(Cert(), Key()),
      StatusIs(Code::kInvalidArgument, "no unencrypted PEM private key"));
  Put("tls.crt", "not PEM\n");
  EXPECT_THAT(
      ReadCertifiedKey(Cert(), Key()),
      StatusIs(Code::kInvalidArgument, "tls.cert_file: " + tls_.cert_file() +
                                           ": holds no PEM certificate"));
  Put("tls.crt", *ReadFile(first_.cert_file) +
                     "-----BEGIN CERTIFICATE-----\nnot base64\n"
                     "-----END CERTIFICATE-----\n");
  EXPECT_THAT(
      ReadCertifiedKey(Cert(), Key()),
      StatusIs(Code::kInvalidArgument, "tls.cert_file: " + tls_.cert_file() +
                                           ": certificate 2 does not parse"));
  EXPECT_THAT(
      ReadCertificateBundle({"tls.client_ca_file", dir_ + "/missing.crt"}),
      StatusIs(Code::kNotFound,
               "tls.client_ca_file: cannot open " + dir_ + "/missing.crt"));
}

TEST_F(TlsFilesTest, ReloaderTakesGoodFilesAndKeepsTheCurrentOnesOverBad) {
  FakeClock clock(absl::Now());
  auto made = TlsCertificateReloader::Create(tls_, &clock);
  ASSERT_THAT(made, IsOk());
  TlsCertificateReloader& reloader = **made;
  EXPECT_EQ(reloader.current()->generation, 1);
  EXPECT_EQ(reloader.current()->identity.subject, "CN=first,O=vte");
  EXPECT_EQ(reloader.current()->client_ca, *ReadFile(ca_.cert_file));
  EXPECT_EQ(reloader.Refresh()->generation, 1);

  // unreadable, mismatched, expired: the first certificate stays
  Put("tls.crt", "garbage");
  EXPECT_EQ(reloader.Refresh()->identity.subject, "CN=first,O=vte");
  Put("tls.crt", *ReadFile(second_.cert_file));
  EXPECT_EQ(reloader.Refresh()->identity.subject, "CN=first,O=vte");
  Install(Issue("old", "/O=vte/CN=old", /*expired=*/true));
  EXPECT_EQ(reloader.Refresh()->identity.subject, "CN=first,O=vte");
  std::filesystem::remove(tls_.cert_file());
  EXPECT_EQ(reloader.Refresh()->generation, 1);

  Install(second_);
  std::shared_ptr<const TlsCertificateReloader::Material> now =
      reloader.Refresh();
  EXPECT_EQ(now->generation, 2);
  EXPECT_EQ(now->identity.subject, "CN=second,O=vte");
  EXPECT_EQ(reloader.Refresh(), now);
  // the same content written again is no new generation
  Install(second_);
  EXPECT_EQ(reloader.Refresh()->generation, 2);
  // a new client CA is one
  auto other = ::vte::testing::CreateTestCa(dir_, "other");
  ASSERT_THAT(other, IsOk());
  Put("ca.crt", *ReadFile(ca_.cert_file) + *ReadFile(other->cert_file));
  EXPECT_EQ(reloader.Refresh()->generation, 3);
}

TEST_F(TlsFilesTest, ACertificateNotValidYetIsTakenWhenItsPeriodStarts) {
  FakeClock clock(absl::Now());
  auto made = TlsCertificateReloader::Create(tls_, &clock);
  ASSERT_THAT(made, IsOk());
  TlsCertificateReloader& reloader = **made;
  // (the clock goes back an hour: the new certificate's period starts then)
  clock.Advance(-absl::Hours(1));
  Install(second_);
  EXPECT_EQ(reloader.Refresh()->identity.subject, "CN=first,O=vte");
  EXPECT_EQ(reloader.Refresh()->identity.subject, "CN=first,O=vte");
  clock.Advance(absl::Hours(1) + absl::Seconds(1));
  EXPECT_EQ(reloader.Refresh()->identity.subject, "CN=second,O=vte");
}

TEST_F(TlsFilesTest, CreateNamesTheFileThatDoesNotCheckOut) {
  FakeClock clock(absl::Now());
  Put("ca.crt", "no CA here");
  EXPECT_THAT(TlsCertificateReloader::Create(tls_, &clock),
              StatusIs(Code::kInvalidArgument,
                       "tls.client_ca_file: " + tls_.client_ca_file() +
                           ": holds no PEM certificate"));
  Put("ca.crt", *ReadFile(ca_.cert_file));
  FakeClock later(absl::Now() + absl::Hours(48));
  EXPECT_THAT(TlsCertificateReloader::Create(tls_, &later),
              StatusIs(Code::kInvalidArgument, "tls.cert_file: "));
}

}  // namespace
}  // namespace vte::serving
