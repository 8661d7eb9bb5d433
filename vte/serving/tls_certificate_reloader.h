// The server's TLS material (the files of a TlsConfig), kept current while
// it runs, so that certificates can be rotated without a restart (a
// Kubernetes Secret update, cert-manager's renewals).
//
// Refresh looks at the files: one stat call each (device, inode, size,
// modification and change times; a Secret volume swaps a symlink, which
// changes the inode). When something changed, every file is read again and
// checked (tls_files.h): a set that checks out and is valid now becomes the
// current material (logged as event=tls_reloaded); one that does not is
// logged once (event=tls_reload_rejected, naming the field, file and
// reason) and the current material stays. A certificate not valid yet is
// taken once its period starts. Files that change while they are read
// (a writer halfway through) are looked at again on the next Refresh,
// without a log line.
//
// Thread-safe. Refresh is cheap when nothing changed, so it can run on
// every new connection (server_credentials.h does).
#ifndef VTE_SERVING_TLS_CERTIFICATE_RELOADER_H_
#define VTE_SERVING_TLS_CERTIFICATE_RELOADER_H_

#include <sys/types.h>

#include <cstdint>
#include <ctime>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "vte/serving/clock.h"
#include "vte/serving/tls_files.h"
#include "vte/v1/server_config.pb.h"

namespace vte::serving {

class TlsCertificateReloader {
  struct Key {
    explicit Key() = default;
  };

 public:
  // What the TLS listener serves with.
  struct Material {
    CertifiedKey identity;   // tls.cert_file and tls.key_file
    std::string client_ca;   // tls.client_ca_file's PEM; "" when unset
    int64_t generation = 0;  // 1 for the files read by Create, +1 per reload
  };

  // Reads and checks the files of `tls` (cert_file and key_file set). Any
  // problem, including a certificate not valid at clock->Now(), is an error
  // naming the field (`field`.cert_file, ...) and the file. `clock` must
  // outlive the reloader.
  static absl::StatusOr<std::unique_ptr<TlsCertificateReloader>> Create(
      const v1::TlsConfig& tls, const Clock* clock = Clock::Real(),
      const std::string& field = "tls");

  // See the file comment; returns the material in use afterwards (never
  // null).
  std::shared_ptr<const Material> Refresh();
  std::shared_ptr<const Material> current() const;

  // Use Create.
  TlsCertificateReloader(Key, const v1::TlsConfig& tls, const Clock* clock,
                         const std::string& field);

 private:
  // What stat said about one file; all zero when it failed.
  struct FileStamp {
    dev_t device = 0;
    ino_t inode = 0;
    off_t size = 0;
    timespec modified = {};
    timespec changed = {};
    bool operator==(const FileStamp& o) const;
  };

  std::vector<FileStamp> StampFiles() const;
  // Reads and checks every file (validity is the caller's).
  absl::StatusOr<Material> Load() const;

  const v1::TlsConfig tls_;
  const Clock* const clock_;
  const std::string field_;  // "tls" or "metrics_tls", for the messages
  mutable std::mutex mu_;
  std::shared_ptr<const Material> current_;       // guarded by mu_
  std::vector<FileStamp> looked_at_;              // guarded by mu_
  absl::Time retry_at_ = absl::InfiniteFuture();  // guarded by mu_
};

}  // namespace vte::serving

#endif  // VTE_SERVING_TLS_CERTIFICATE_RELOADER_H_
