// Server configuration: defaults, validation naming the field, files.
#include "vte/serving/server_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "tests/test_util/status_matchers.h"
#include "vte/util/file_util.h"

namespace vte::serving {
namespace {

using ::vte::testing::IsOk;
using ::vte::testing::StatusIs;

TEST(ServerConfigTest, DefaultsFillEveryUnsetField) {
  v1::ServerConfig c = WithDefaults({});
  EXPECT_EQ(c.listen_address(), "0.0.0.0:8500");
  EXPECT_EQ(c.metrics_address(), "0.0.0.0:8501");
  EXPECT_EQ(c.model_repository(), "models");
  EXPECT_EQ(c.poll_interval_seconds(), 1.0);
  EXPECT_EQ(c.worker_threads(), 2);
  EXPECT_EQ(c.torch_threads_per_worker(), 1);
  EXPECT_FALSE(c.batching().enabled());
  EXPECT_EQ(c.batching().max_batch_size(), 64);
  EXPECT_EQ(c.batching().max_queue_delay_micros(), 0);
  EXPECT_EQ(c.limits().max_message_bytes(), 64 << 20);
  EXPECT_EQ(c.limits().max_steps_per_trajectory(), 1000);
  EXPECT_EQ(c.limits().queue_size(), 256);
  EXPECT_EQ(c.shutdown_grace_seconds(), 10.0);
  EXPECT_EQ(c.admin_address(), "127.0.0.1:8502");
  EXPECT_FALSE(c.has_tls());
  EXPECT_EQ(c.streaming().first_message_timeout_seconds(), 5.0);
  EXPECT_EQ(c.streaming().max_streams_per_peer(), 16);
  EXPECT_EQ(c.retain_previous_seconds(), 60.0);
  EXPECT_THAT(ValidateServerConfig(c), IsOk());
}

TEST(ServerConfigTest, AdminAddressIsLoopbackUnixOrNone) {
  for (const char* ok : {"127.0.0.1:8502", "127.0.0.1:0", "localhost:9000",
                         "[::1]:8502", "unix:/run/vte/admin.sock", "none"}) {
    v1::ServerConfig c;
    c.set_admin_address(ok);
    EXPECT_THAT(ValidateServerConfig(WithDefaults(c)), IsOk()) << ok;
  }
  v1::ServerConfig c;
  c.set_admin_address("0.0.0.0:8502");
  EXPECT_THAT(ValidateServerConfig(WithDefaults(c)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "admin_address: '0.0.0.0:8502' is not a loopback"));
  c.set_admin_address("unix:");
  EXPECT_THAT(ValidateServerConfig(WithDefaults(c)),
              StatusIs(absl::StatusCode::kInvalidArgument, "admin_address"));
  c.set_listen_address("127.0.0.1:8500");
  c.set_admin_address("127.0.0.1:8500");
  EXPECT_THAT(
      ValidateServerConfig(WithDefaults(c)),
      StatusIs(absl::StatusCode::kInvalidArgument, "is also listen_address"));
}

TEST(ServerConfigTest, TlsFieldsThatGoTogetherAreNamed) {
  auto with = [](auto edit) {
    v1::ServerConfig c = WithDefaults({});
    edit(c);
    return ValidateServerConfig(c);
  };
  EXPECT_THAT(with([](v1::ServerConfig& c) {
                c.mutable_tls()->set_cert_file("/etc/vte/tls/tls.crt");
                c.mutable_tls()->set_key_file("/etc/vte/tls/tls.key");
                c.mutable_tls()->set_client_ca_file("/etc/vte/tls/ca.crt");
                c.mutable_tls()->set_require_client_cert(true);
                c.add_admin_identities("CN=ops,O=vte");
              }),
              IsOk());
  EXPECT_THAT(with([](v1::ServerConfig& c) {
                c.mutable_tls()->set_cert_file("/etc/vte/tls/tls.crt");
              }),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "tls.key_file: unset, but tls.cert_file is set"));
  EXPECT_THAT(with([](v1::ServerConfig& c) {
                c.mutable_tls()->set_client_ca_file("/etc/vte/tls/ca.crt");
              }),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "tls.client_ca_file: set without tls.cert_file"));
  EXPECT_THAT(with([](v1::ServerConfig& c) {
                c.mutable_tls()->set_cert_file("/etc/vte/tls/tls.crt");
                c.mutable_tls()->set_key_file("/etc/vte/tls/tls.key");
                c.mutable_tls()->set_require_client_cert(true);
              }),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "tls.require_client_cert: needs tls.client_ca_file"));
  EXPECT_THAT(
      with([](v1::ServerConfig& c) { c.add_admin_identities("CN=ops,O=vte"); }),
      StatusIs(absl::StatusCode::kInvalidArgument,
               "admin_identities: need tls.client_ca_file"));
}

TEST(ServerConfigTest, ExplicitZeroPollIntervalAndGraceAreKept) {
  v1::ServerConfig c;
  c.set_poll_interval_seconds(0);
  c.set_shutdown_grace_seconds(0);
  c.set_retain_previous_seconds(0);
  c = WithDefaults(c);
  EXPECT_EQ(c.poll_interval_seconds(), 0.0);
  EXPECT_EQ(c.shutdown_grace_seconds(), 0.0);
  EXPECT_EQ(c.retain_previous_seconds(), 0.0);
}

TEST(ServerConfigTest, BadFieldsAreNamed) {
  v1::ServerConfig c = WithDefaults({});
  c.mutable_limits()->set_queue_size(-1);
  EXPECT_THAT(
      ValidateServerConfig(c),
      StatusIs(absl::StatusCode::kInvalidArgument, "limits.queue_size: -1"));
  c = WithDefaults({});
  c.set_listen_address("8500");
  EXPECT_THAT(
      ValidateServerConfig(c),
      StatusIs(absl::StatusCode::kInvalidArgument, "listen_address: '8500'"));
  c = WithDefaults({});
  c.set_poll_interval_seconds(-2);
  EXPECT_THAT(
      ValidateServerConfig(c),
      StatusIs(absl::StatusCode::kInvalidArgument, "poll_interval_seconds"));
  c = WithDefaults({});
  c.mutable_streaming()->set_first_message_timeout_seconds(-1);
  EXPECT_THAT(ValidateServerConfig(c),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "streaming.first_message_timeout_seconds: -1"));
  c = WithDefaults({});
  c.mutable_streaming()->set_max_streams_per_peer(-3);
  EXPECT_THAT(ValidateServerConfig(c),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "streaming.max_streams_per_peer: -3"));
  c = WithDefaults({});
  c.set_retain_previous_seconds(-1);
  EXPECT_THAT(
      ValidateServerConfig(c),
      StatusIs(absl::StatusCode::kInvalidArgument, "retain_previous_seconds"));
  c = WithDefaults({});
  c.set_metrics_address("none");
  EXPECT_THAT(ValidateServerConfig(c), IsOk());
}

TEST(ServerConfigTest, LoadNamesFileAndLine) {
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/server_good.pbtxt";
  ASSERT_TRUE(WriteFileAtomically(good,
                                  "listen_address: \"127.0.0.1:0\"\n"
                                  "batching { enabled: true }\n")
                  .ok());
  auto c = LoadServerConfig(good);
  ASSERT_THAT(c, IsOk());
  EXPECT_EQ(c->listen_address(), "127.0.0.1:0");
  EXPECT_TRUE(c->batching().enabled());
  EXPECT_EQ(c->batching().max_batch_size(), 64);

  const std::string typo = dir + "/server_typo.pbtxt";
  ASSERT_TRUE(
      WriteFileAtomically(typo, "worker_threads: 2\nworker_thread: 3\n").ok());
  EXPECT_THAT(
      LoadServerConfig(typo),
      StatusIs(absl::StatusCode::kInvalidArgument, "server_typo.pbtxt:2:"));

  const std::string bad = dir + "/server_bad.pbtxt";
  ASSERT_TRUE(
      WriteFileAtomically(bad, "limits { max_steps_per_trajectory: -5 }\n")
          .ok());
  EXPECT_THAT(
      LoadServerConfig(bad),
      StatusIs(absl::StatusCode::kInvalidArgument,
               "server_bad.pbtxt: limits.max_steps_per_trajectory: -5"));
  EXPECT_FALSE(LoadServerConfig(dir + "/missing.pbtxt").ok());
}

TEST(ServerConfigTest, ShippedConfigLoads) {
  const char* src = VTE_SOURCE_ROOT;
  auto c = LoadServerConfig(std::string(src) + "/deploy/server.pbtxt");
  ASSERT_THAT(c, IsOk());
  EXPECT_EQ(c->listen_address(), "0.0.0.0:8500");
  EXPECT_EQ(c->metrics_address(), "0.0.0.0:8501");
  EXPECT_EQ(c->model_repository(), "models");
  EXPECT_EQ(c->admin_address(), "127.0.0.1:8502");
  EXPECT_FALSE(c->has_tls());
  // every shipped limit can bind: the total is below what the per-trajectory
  // limits admit, and the largest request it admits (Walker2d: 17 + 6
  // floats a step, and its reward) fits in a message
  const v1::ServerLimits& l = c->limits();
  EXPECT_LT(l.max_total_steps_per_call(),
            l.max_trajectories_per_call() * l.max_steps_per_trajectory());
  EXPECT_GE(l.max_total_steps_per_call(), l.max_steps_per_trajectory());
  EXPECT_GT(l.max_message_bytes(), l.max_total_steps_per_call() * 24 * 4);
  EXPECT_LE(c->streaming().max_streams_per_peer(),
            c->streaming().max_streams());
}

TEST(ServerConfigTest, DefaultLimitsCanEachBind) {
  const v1::ServerLimits l = WithDefaults({}).limits();
  EXPECT_LT(l.max_total_steps_per_call(),
            l.max_trajectories_per_call() * l.max_steps_per_trajectory());
  EXPECT_GT(l.max_message_bytes(), l.max_total_steps_per_call() * 24 * 4);
}

TEST(ServerConfigTest, ShippedConfigsCommentedTlsExampleIsValid) {
  const char* src = VTE_SOURCE_ROOT;
  auto text = ReadFile(std::string(src) + "/deploy/server.pbtxt");
  ASSERT_THAT(text, IsOk());
  // uncomment the tls block and the admin_identities line
  std::string uncommented;
  bool in_block = false;
  for (absl::string_view line : absl::StrSplit(*text, '\n')) {
    const bool opens = absl::StartsWith(line, "# tls {");
    const bool identity = absl::StartsWith(line, "# admin_identities:");
    if (opens || in_block || identity) {
      in_block = (opens || in_block) && !absl::StartsWith(line, "# }");
      line.remove_prefix(2);
    }
    absl::StrAppend(&uncommented, line, "\n");
  }
  const std::string path = ::testing::TempDir() + "/server_tls.pbtxt";
  ASSERT_THAT(WriteFileAtomically(path, uncommented), IsOk());
  auto c = LoadServerConfig(path);
  ASSERT_THAT(c, IsOk());
  EXPECT_EQ(c->tls().cert_file(), "/etc/vte/tls/tls.crt");
  EXPECT_EQ(c->tls().key_file(), "/etc/vte/tls/tls.key");
  EXPECT_EQ(c->tls().client_ca_file(), "/etc/vte/tls/ca.crt");
  EXPECT_TRUE(c->tls().require_client_cert());
  EXPECT_EQ(c->admin_identities_size(), 1);
}

}  // namespace
}  // namespace vte::serving
