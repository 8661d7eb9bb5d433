// Reading and checking PEM certificate and key files: the server's tls
// block (server_config.proto TlsConfig) and vte-client's --tls_* flags.
//
// Errors start with "<what>: <path>: ", `what` being the config field or the
// flag the path came from ("tls.key_file: /etc/vte/tls/tls.key: is not the
// private key of the certificate in tls.cert_file ..."). A file that cannot
// be read keeps ReadFile's code; everything else is InvalidArgument.
//
// Free functions without shared state; safe from any thread.
#ifndef VTE_SERVING_TLS_FILES_H_
#define VTE_SERVING_TLS_FILES_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace vte::serving {

// Where a PEM file came from, for the messages.
struct PemSource {
  std::string what;  // "tls.cert_file", "--tls_cert", ...
  std::string path;
};

// A certificate chain and the private key of its leaf, as PEM text.
struct CertifiedKey {
  std::string cert_chain;   // every certificate of the file, leaf first
  std::string private_key;  // unencrypted
  std::string subject;      // the leaf's, RFC 2253 ("CN=vte-server,O=vte")
  absl::Time not_before;    // the leaf's validity period
  absl::Time not_after;
};

// Reads `cert` (one or more PEM certificates, all of which must parse) and
// `key` (an unencrypted PEM private key, which must belong to the first
// certificate). The validity period is reported, not checked.
absl::StatusOr<CertifiedKey> ReadCertifiedKey(const PemSource& cert,
                                              const PemSource& key);

// OK if `key`'s leaf certificate (read from `cert`) is valid at `now`; else
// "<what>: <path>: expired at <time>" or "... not valid before <time>".
absl::Status CheckValidAt(const CertifiedKey& key, const PemSource& cert,
                          absl::Time now);

// The PEM text of `ca` if it holds one or more certificates, all of which
// parse (a bundle of CA certificates).
absl::StatusOr<std::string> ReadCertificateBundle(const PemSource& ca);

}  // namespace vte::serving

#endif  // VTE_SERVING_TLS_FILES_H_
