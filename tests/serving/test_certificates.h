// Certificates made at test time with the openssl command (Debian's
// openssl package): a CA, and leaf certificates it issues with a given
// subject, subjectAltName and validity. EC P-256 keys, which openssl makes
// in milliseconds.
#ifndef VTE_TESTS_SERVING_TEST_CERTIFICATES_H_
#define VTE_TESTS_SERVING_TEST_CERTIFICATES_H_

#include <string>

#include "absl/status/statusor.h"

namespace vte::testing {

// A certificate and its private key, as PEM files.
struct CertificateFiles {
  std::string cert_file;
  std::string key_file;
};

struct IssueOptions {
  std::string subject = "/O=vte/CN=vte-server";  // openssl -subj form
  std::string alt_names = "DNS:localhost,IP:127.0.0.1";
  // true: the certificate expired a day ago
  bool expired = false;
};

// A self-signed CA "CN=<name>" in <dir>/<name>.crt and <dir>/<name>.key.
absl::StatusOr<CertificateFiles> CreateTestCa(const std::string& dir,
                                              const std::string& name);

// A certificate for both server and client use, issued by `ca`, in
// <dir>/<name>.crt and <dir>/<name>.key.
absl::StatusOr<CertificateFiles> IssueCertificate(
    const CertificateFiles& ca, const std::string& dir, const std::string& name,
    const IssueOptions& options = {});

}  // namespace vte::testing

#endif  // VTE_TESTS_SERVING_TEST_CERTIFICATES_H_
