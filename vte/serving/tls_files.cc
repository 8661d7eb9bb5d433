#include "vte/serving/tls_files.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <ctime>
#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/util/file_util.h"

namespace vte::serving {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using BioPtr = std::unique_ptr<BIO, BioFree>;
using X509Ptr = std::unique_ptr<X509, X509Free>;
using KeyPtr = std::unique_ptr<EVP_PKEY, KeyFree>;

absl::Status Bad(const PemSource& source, absl::string_view why) {
  return absl::InvalidArgumentError(
      absl::StrCat(source.what, ": ", source.path, ": ", why));
}

// The oldest queued OpenSSL error as text; clears the queue.
std::string TakeOpenSslError() {
  const unsigned long code = ERR_get_error();
  char text[256] = "unknown error";
  if (code != 0) ERR_error_string_n(code, text, sizeof(text));
  ERR_clear_error();
  return text;
}

absl::StatusOr<std::string> Read(const PemSource& source) {
  auto text = ReadFile(source.path);
  if (!text.ok()) {
    // (ReadFile's message names the path)
    return absl::Status(
        text.status().code(),
        absl::StrCat(source.what, ": ", text.status().message()));
  }
  return text;
}

BioPtr MemoryBio(const std::string& text) {
  return BioPtr(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

// Every certificate of `pem` in order; an error if there is none or one
// does not parse. (Other PEM blocks are skipped, as OpenSSL does.)
absl::StatusOr<std::vector<X509Ptr>> ParseCertificates(
    const std::string& pem, const PemSource& source) {
  ERR_clear_error();
  BioPtr bio = MemoryBio(pem);
  std::vector<X509Ptr> certs;
  while (X509* x = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr)) {
    certs.emplace_back(x);
  }
  // the end of the text shows as PEM_R_NO_START_LINE
  const unsigned long last = ERR_peek_last_error();
  const bool clean_end =
      last == 0 || (ERR_GET_LIB(last) == ERR_LIB_PEM &&
                    ERR_GET_REASON(last) == PEM_R_NO_START_LINE);
  if (!clean_end) {
    return Bad(source,
               absl::StrCat("certificate ", certs.size() + 1,
                            " does not parse (", TakeOpenSslError(), ")"));
  }
  ERR_clear_error();
  if (certs.empty()) return Bad(source, "holds no PEM certificate");
  return certs;
}

// A passphrase callback that has none: encrypted keys fail instead of
// prompting on the terminal.
int NoPassphrase(char*, int, int, void*) { return 0; }

absl::Time ToTime(const ASN1_TIME* t) {
  struct tm parts = {};
  if (ASN1_TIME_to_tm(t, &parts) != 1) return absl::InfinitePast();
  return absl::FromTM(parts, absl::UTCTimeZone());
}

std::string SubjectOf(X509* cert) {
  BioPtr out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0,
                     XN_FLAG_RFC2253);
  char* data = nullptr;
  const long size = BIO_get_mem_data(out.get(), &data);
  return std::string(data, size > 0 ? static_cast<size_t>(size) : 0);
}

std::string FormatUtc(absl::Time t) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", t, absl::UTCTimeZone());
}

}  // namespace

absl::StatusOr<CertifiedKey> ReadCertifiedKey(const PemSource& cert,
                                              const PemSource& key) {
  auto chain_pem = Read(cert);
  if (!chain_pem.ok()) return chain_pem.status();
  auto chain = ParseCertificates(*chain_pem, cert);
  if (!chain.ok()) return chain.status();
  auto key_pem = Read(key);
  if (!key_pem.ok()) return key_pem.status();
  ERR_clear_error();
  BioPtr bio = MemoryBio(*key_pem);
  KeyPtr pkey(
      PEM_read_bio_PrivateKey(bio.get(), nullptr, NoPassphrase, nullptr));
  if (pkey == nullptr) {
    return Bad(key, absl::StrCat("holds no unencrypted PEM private key (",
                                 TakeOpenSslError(), ")"));
  }
  X509* leaf = chain->front().get();
  if (X509_check_private_key(leaf, pkey.get()) != 1) {
    ERR_clear_error();
    return Bad(key,
               absl::StrCat("is not the private key of the certificate in ",
                            cert.what, " (", cert.path, ")"));
  }
  CertifiedKey out;
  out.cert_chain = *std::move(chain_pem);
  out.private_key = *std::move(key_pem);
  out.subject = SubjectOf(leaf);
  out.not_before = ToTime(X509_get0_notBefore(leaf));
  out.not_after = ToTime(X509_get0_notAfter(leaf));
  return out;
}

absl::Status CheckValidAt(const CertifiedKey& key, const PemSource& cert,
                          absl::Time now) {
  if (now < key.not_before) {
    return Bad(cert, absl::StrCat("'", key.subject, "' is not valid before ",
                                  FormatUtc(key.not_before)));
  }
  if (now > key.not_after) {
    return Bad(cert, absl::StrCat("'", key.subject, "' expired at ",
                                  FormatUtc(key.not_after)));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadCertificateBundle(const PemSource& ca) {
  auto pem = Read(ca);
  if (!pem.ok()) return pem.status();
  if (auto certs = ParseCertificates(*pem, ca); !certs.ok())
    return certs.status();
  return pem;
}

}  // namespace vte::serving
