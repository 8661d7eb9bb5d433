#include "tests/serving/test_certificates.h"

#include <atomic>
#include <filesystem>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/test_util/server_process.h"
#include "vte/util/file_util.h"

namespace vte::testing {
namespace {

constexpr char kOpenssl[] = "/usr/bin/openssl";

absl::Status Openssl(std::vector<std::string> args) {
  args.insert(args.begin(), kOpenssl);
  CommandResult r = RunCommand(args, absl::Seconds(60));
  if (r.exit_code == 0) return absl::OkStatus();
  return absl::InternalError(
      absl::StrCat(args[1], " exited with ", r.exit_code, ": ", r.err, r.out));
}

std::vector<std::string> EcKey(const std::string& key_file) {
  return {"-newkey", "ec",      "-pkeyopt", "ec_paramgen_curve:prime256v1",
          "-nodes",  "-keyout", key_file};
}

}  // namespace

absl::StatusOr<CertificateFiles> CreateTestCa(const std::string& dir,
                                              const std::string& name) {
  std::filesystem::create_directories(dir);
  CertificateFiles ca = {dir + "/" + name + ".crt", dir + "/" + name + ".key"};
  std::vector<std::string> args = {"req", "-x509"};
  for (std::string& a : EcKey(ca.key_file)) args.push_back(std::move(a));
  for (const char* a :
       {"-days", "2", "-addext", "basicConstraints=critical,CA:TRUE", "-addext",
        "keyUsage=critical,keyCertSign,cRLSign"}) {
    args.push_back(a);
  }
  args.insert(args.end(), {"-subj", "/CN=" + name, "-out", ca.cert_file});
  if (auto s = Openssl(args); !s.ok()) return s;
  return ca;
}

absl::StatusOr<CertificateFiles> IssueCertificate(const CertificateFiles& ca,
                                                  const std::string& dir,
                                                  const std::string& name,
                                                  const IssueOptions& options) {
  static std::atomic<int> serial{1};
  std::filesystem::create_directories(dir);
  const std::string base = dir + "/" + name;
  CertificateFiles out = {base + ".crt", base + ".key"};
  std::vector<std::string> request = {"req", "-new"};
  for (std::string& a : EcKey(out.key_file)) request.push_back(std::move(a));
  request.insert(request.end(),
                 {"-subj", options.subject, "-out", base + ".csr"});
  if (auto s = Openssl(request); !s.ok()) return s;
  const std::string extensions =
      absl::StrCat("subjectAltName=", options.alt_names,
                   "\nbasicConstraints=CA:FALSE\n"
                   "extendedKeyUsage=serverAuth,clientAuth\n");
  if (auto s = WriteFileAtomically(base + ".ext", extensions); !s.ok())
    return s;
  // -days -1: valid from now until a day ago, i.e. expired
  if (auto s =
          Openssl({"x509", "-req", "-in", base + ".csr", "-CA", ca.cert_file,
                   "-CAkey", ca.key_file, "-set_serial", absl::StrCat(serial++),
                   "-days", options.expired ? "-1" : "1", "-extfile",
                   base + ".ext", "-out", out.cert_file});
      !s.ok()) {
    return s;
  }
  return out;
}

}  // namespace vte::testing
