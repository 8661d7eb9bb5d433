#include "vte/serving/tls_certificate_reloader.h"

#include <sys/stat.h>

#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/serving/log.h"

namespace vte::serving {
namespace {

PemSource CertSource(const v1::TlsConfig& tls, const std::string& field) {
  return {field + ".cert_file", tls.cert_file()};
}
PemSource KeySource(const v1::TlsConfig& tls, const std::string& field) {
  return {field + ".key_file", tls.key_file()};
}
PemSource CaSource(const v1::TlsConfig& tls, const std::string& field) {
  return {field + ".client_ca_file", tls.client_ca_file()};
}

bool SameTime(const timespec& a, const timespec& b) {
  return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec;
}

bool SameContent(const TlsCertificateReloader::Material& a,
                 const TlsCertificateReloader::Material& b) {
  return a.identity.cert_chain == b.identity.cert_chain &&
         a.identity.private_key == b.identity.private_key &&
         a.client_ca == b.client_ca;
}

std::string FormatUtc(absl::Time t) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", t, absl::UTCTimeZone());
}

}  // namespace

bool TlsCertificateReloader::FileStamp::operator==(const FileStamp& o) const {
  return device == o.device && inode == o.inode && size == o.size &&
         SameTime(modified, o.modified) && SameTime(changed, o.changed);
}

absl::StatusOr<std::unique_ptr<TlsCertificateReloader>>
TlsCertificateReloader::Create(const v1::TlsConfig& tls, const Clock* clock,
                               const std::string& field) {
  auto reloader =
      std::make_unique<TlsCertificateReloader>(Key(), tls, clock, field);
  reloader->looked_at_ = reloader->StampFiles();
  auto material = reloader->Load();
  if (!material.ok()) return material.status();
  if (auto s = CheckValidAt(material->identity, CertSource(tls, field),
                            clock->Now());
      !s.ok()) {
    return s;
  }
  material->generation = 1;
  reloader->current_ = std::make_shared<const Material>(*std::move(material));
  return reloader;
}

TlsCertificateReloader::TlsCertificateReloader(Key, const v1::TlsConfig& tls,
                                               const Clock* clock,
                                               const std::string& field)
    : tls_(tls), clock_(clock), field_(field) {}

std::vector<TlsCertificateReloader::FileStamp>
TlsCertificateReloader::StampFiles() const {
  std::vector<FileStamp> stamps;
  for (const std::string* path :
       {&tls_.cert_file(), &tls_.key_file(), &tls_.client_ca_file()}) {
    FileStamp stamp;
    struct stat st = {};
    if (!path->empty() && ::stat(path->c_str(), &st) == 0) {
      stamp.device = st.st_dev;
      stamp.inode = st.st_ino;
      stamp.size = st.st_size;
      stamp.modified = st.st_mtim;
      stamp.changed = st.st_ctim;
    }
    stamps.push_back(stamp);
  }
  return stamps;
}

absl::StatusOr<TlsCertificateReloader::Material> TlsCertificateReloader::Load()
    const {
  Material m;
  auto identity =
      ReadCertifiedKey(CertSource(tls_, field_), KeySource(tls_, field_));
  if (!identity.ok()) return identity.status();
  m.identity = *std::move(identity);
  if (!tls_.client_ca_file().empty()) {
    auto ca = ReadCertificateBundle(CaSource(tls_, field_));
    if (!ca.ok()) return ca.status();
    m.client_ca = *std::move(ca);
  }
  return m;
}

std::shared_ptr<const TlsCertificateReloader::Material>
TlsCertificateReloader::current() const {
  std::lock_guard<std::mutex> lock(mu_);
  return current_;
}

std::shared_ptr<const TlsCertificateReloader::Material>
TlsCertificateReloader::Refresh() {
  std::lock_guard<std::mutex> lock(mu_);
  const std::vector<FileStamp> before = StampFiles();
  const absl::Time now = clock_->Now();
  if (before == looked_at_ && now < retry_at_) return current_;
  auto loaded = Load();
  // a writer is halfway through: look again next time
  if (StampFiles() != before) return current_;
  looked_at_ = before;
  retry_at_ = absl::InfiniteFuture();
  const int64_t kept = current_->generation;
  if (!loaded.ok()) {
    Log(LogLevel::kWarning, "tls_reload_rejected",
        {{"error", loaded.status().message()}, {"kept_generation", kept}});
    return current_;
  }
  if (now < loaded->identity.not_before) {
    retry_at_ = loaded->identity.not_before;
    Log(LogLevel::kWarning, "tls_reload_deferred",
        {{"subject", loaded->identity.subject},
         {"not_before", FormatUtc(loaded->identity.not_before)},
         {"kept_generation", kept}});
    return current_;
  }
  if (auto s = CheckValidAt(loaded->identity, CertSource(tls_, field_), now);
      !s.ok()) {
    Log(LogLevel::kWarning, "tls_reload_rejected",
        {{"error", s.message()}, {"kept_generation", kept}});
    return current_;
  }
  if (SameContent(*loaded, *current_)) return current_;
  loaded->generation = kept + 1;
  current_ = std::make_shared<const Material>(*std::move(loaded));
  Log(LogLevel::kInfo, "tls_reloaded",
      {{"subject", current_->identity.subject},
       {"not_after", FormatUtc(current_->identity.not_after)},
       {"generation", current_->generation}});
  return current_;
}

}  // namespace vte::serving
