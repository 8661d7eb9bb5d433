// Reading, completing and checking a vte-server configuration
// (vte.v1.ServerConfig, documented in proto/vte/v1/server_config.proto).
#ifndef VTE_SERVING_SERVER_CONFIG_H_
#define VTE_SERVING_SERVER_CONFIG_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "vte/v1/server_config.pb.h"

namespace vte::serving {

// Fills every unset field with its documented default.
v1::ServerConfig WithDefaults(v1::ServerConfig config);

// InvalidArgument naming the first bad field ("limits.queue_size: -1, must be
// >= 1"). Expects a config that went through WithDefaults.
absl::Status ValidateServerConfig(const v1::ServerConfig& config);

// Reads a text-format ServerConfig, applies defaults and validates it.
// Errors name the file and the line or field.
absl::StatusOr<v1::ServerConfig> LoadServerConfig(const std::string& path);

// The config's durations as absl::Duration.
absl::Duration PollInterval(const v1::ServerConfig& config);
absl::Duration ShutdownGrace(const v1::ServerConfig& config);
absl::Duration DrainNotice(const v1::ServerConfig& config);
absl::Duration StreamIdleTimeout(const v1::ServerConfig& c);
absl::Duration StreamFirstMessageTimeout(const v1::ServerConfig& c);
absl::Duration RetainPrevious(const v1::ServerConfig& c);
absl::Duration MaxQueueDelay(const v1::ServerConfig& config);

}  // namespace vte::serving

#endif  // VTE_SERVING_SERVER_CONFIG_H_
