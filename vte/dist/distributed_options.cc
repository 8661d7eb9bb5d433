#include "vte/dist/distributed_options.h"

#include <cstdlib>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace vte {
namespace {

// The integer of variable `name`, if set.
absl::StatusOr<std::optional<int64_t>> IntVariable(
    const std::function<const char*(const char*)>& getenv, const char* name) {
  const char* text = getenv(name);
  if (text == nullptr || *text == '\0') return std::optional<int64_t>();
  int64_t v = 0;
  if (!absl::SimpleAtoi(text, &v)) {
    return absl::InvalidArgumentError(
        absl::StrCat("environment ", name, "=", text, " is not an integer"));
  }
  return std::optional<int64_t>(v);
}

}  // namespace

absl::StatusOr<DistributedOptions> ResolveDistributedOptions(
    const DistributedFlags& flags,
    const std::function<const char*(const char*)>& getenv_fn) {
  const std::function<const char*(const char*)> getenv =
      getenv_fn ? getenv_fn : [](const char* n) { return std::getenv(n); };
  DistributedOptions o;
  // a value and where it came from, for the error messages
  auto pick = [&](const std::optional<int64_t>& flag, const char* variable,
                  const char* flag_name, int64_t fallback,
                  std::string* source) -> absl::StatusOr<int64_t> {
    if (flag.has_value()) {
      *source = absl::StrCat("--", flag_name);
      return *flag;
    }
    auto env = IntVariable(getenv, variable);
    if (!env.ok()) return env.status();
    *source = absl::StrCat("environment ", variable);
    return env->value_or(fallback);
  };
  std::string world_from, rank_from, port_from;
  auto world =
      pick(flags.world_size, "WORLD_SIZE", "world_size", 1, &world_from);
  if (!world.ok()) return world.status();
  auto rank = pick(flags.rank, "RANK", "rank", 0, &rank_from);
  if (!rank.ok()) return rank.status();
  auto port = pick(flags.master_port, "MASTER_PORT", "master_port",
                   o.master_port, &port_from);
  if (!port.ok()) return port.status();
  auto local = IntVariable(getenv, "LOCAL_RANK");
  if (!local.ok()) return local.status();
  if (*world < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(world_from, ": world size ", *world, " is below 1"));
  }
  if (*rank < 0 || *rank >= *world) {
    return absl::InvalidArgumentError(absl::StrCat(
        rank_from, ": rank ", *rank, " is outside [0, ", *world, ")"));
  }
  if (*port < 1 || *port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat(port_from, ": port ", *port, " is outside [1, 65535]"));
  }
  o.world_size = static_cast<int>(*world);
  o.rank = static_cast<int>(*rank);
  o.master_port = static_cast<int>(*port);
  o.local_rank = static_cast<int>(local->value_or(*rank));
  if (flags.master_addr.has_value()) {
    o.master_addr = *flags.master_addr;
  } else if (const char* addr = getenv("MASTER_ADDR");
             addr != nullptr && *addr != '\0') {
    o.master_addr = addr;
  }
  if (flags.timeout_seconds.has_value()) {
    if (!(*flags.timeout_seconds > 0)) {
      return absl::InvalidArgumentError(
          "--dist_timeout: the collective timeout must be positive");
    }
    o.timeout = std::chrono::milliseconds(
        static_cast<int64_t>(*flags.timeout_seconds * 1000));
  }
  return o;
}

}  // namespace vte
