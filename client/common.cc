#include "client/common.h"

#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace vte::client_cli {

void ServerFlags::Register(FlagSet& flags) {
  flags.String("server", &server,
               "host:port, or dns:///name:port to balance over every address");
  flags.Double("timeout", &timeout_seconds, "deadline of each call, seconds");
  flags.String("tls_ca", &tls.ca_file,
               "PEM CA certificates the server's certificate must chain to; "
               "set: TLS (default: plaintext)");
  flags.String("tls_cert", &tls.cert_file,
               "PEM client certificate chain, for mutual TLS (with --tls_key)");
  flags.String("tls_key", &tls.key_file, "PEM private key of --tls_cert");
  flags.String("tls_server_name", &tls.server_name,
               "name the server's certificate must carry (default: the host "
               "of --server)");
}

absl::StatusOr<client::VteClient> ServerFlags::Connect() const {
  return client::VteClient::Connect(server, tls,
                                    absl::Seconds(timeout_seconds));
}

int Fail(const std::string& command, const absl::Status& status) {
  return PrintCommandError(absl::StrCat("vte-client ", command),
                           status.ToString(), 1);
}

int UsageError(const std::string& command, absl::string_view message) {
  return PrintCommandError(absl::StrCat("vte-client ", command), message, 2);
}

absl::Status ParseDemo(const std::string& spec, std::string* path,
                       int* episode) {
  size_t colon = spec.rfind(':');
  if (colon == std::string::npos || colon == 0 ||
      !absl::SimpleAtoi(spec.substr(colon + 1), episode) || *episode < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--demo: '", spec, "' is not <dataset.h5>:<episode index>"));
  }
  *path = spec.substr(0, colon);
  return absl::OkStatus();
}

int LoadDemo(const std::string& command, const std::string& spec,
             client::Demonstration* demo) {
  std::string path;
  int episode = 0;
  if (auto s = ParseDemo(spec, &path, &episode); !s.ok()) {
    return UsageError(command, s.message());
  }
  auto read = client::ReadDemonstration(path, episode);
  if (!read.ok()) return Fail(command, read.status());
  *demo = *std::move(read);
  return -1;
}

}  // namespace vte::client_cli
