// Shared set-up of the end-to-end serving tests: a model repository of test
// bundles on disk, a server process over it, clients of its data plane and
// of its admin listener, in-process copies of
// the same bundles to compare answers with, and synthetic trajectories.
#ifndef VTE_TESTS_SERVING_END_TO_END_FIXTURE_H_
#define VTE_TESTS_SERVING_END_TO_END_FIXTURE_H_

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/serving/test_bundle.h"
#include "tests/test_util/server_process.h"
#include "tests/test_util/status_matchers.h"
#include "vte/client/vte_client.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte::testing {

// A random trajectory with `steps` steps.
inline v1::Trajectory MakeTrajectory(int steps, int obs_dim, int act_dim,
                                     uint64_t seed) {
  Rng rng(seed);
  v1::Trajectory t;
  t.set_steps(steps);
  for (int i = 0; i < steps * obs_dim; ++i)
    t.add_observations(rng.Uniform(-2.0, 2.0));
  for (int i = 0; i < steps * act_dim; ++i)
    t.add_actions(rng.Uniform(-1.0, 1.0));
  return t;
}

// The request trajectory as a bundle input (pointing into `t`).
inline TrajectoryInput View(const v1::Trajectory& t) {
  return {absl::MakeConstSpan(t.observations().data(), t.observations_size()),
          absl::MakeConstSpan(t.actions().data(), t.actions_size()), t.steps(),
          absl::MakeConstSpan(t.rewards().data(), t.rewards_size())};
}

class EndToEndTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshTestDir();
    repo_ = dir_ + "/models";
  }

  // Writes models.pbtxt naming `models` and publishes each spec.
  void WriteRepository(const std::vector<TestBundleSpec>& specs,
                       const std::string& extra_model_options = "") {
    std::string config;
    std::vector<std::string> seen;
    for (const TestBundleSpec& s : specs) {
      if (std::find(seen.begin(), seen.end(), s.name) == seen.end()) {
        absl::StrAppend(&config, "models { name: \"", s.name, "\" ",
                        extra_model_options, "}\n");
        seen.push_back(s.name);
      }
      ASSERT_THAT(PublishTestBundle(repo_ + "/" + s.name, s), IsOk());
    }
    ASSERT_THAT(WriteFileAtomically(repo_ + "/models.pbtxt", config), IsOk());
  }

  // Starts the server with `extra` config lines (poll interval off unless set).
  void StartServer(const std::string& extra = "poll_interval_seconds: 0\n") {
    auto server = ServerProcess::Start(
        dir_, absl::StrCat("model_repository: \"", repo_, "\"\n", extra));
    ASSERT_THAT(server, IsOk());
    server_ = *std::move(server);
    client_ = std::make_unique<client::VteClient>(
        client::MakeChannel(server_->address()), absl::Seconds(30));
    admin_client_ = std::make_unique<client::VteClient>(
        client::MakeChannel(server_->admin_address()), absl::Seconds(30));
  }

  // The same bundle the server loaded, in this process.
  std::unique_ptr<Bundle> InProcess(const std::string& model, int64_t version) {
    auto b = LoadTestBundle(absl::StrCat(repo_, "/", model, "/", version));
    EXPECT_THAT(b, IsOk());
    return b.ok() ? *std::move(b) : nullptr;
  }

  std::string dir_, repo_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<client::VteClient> client_;
  // on the admin listener, where ReloadModels is answered
  std::unique_ptr<client::VteClient> admin_client_;
};

// Element-wise |a - b| <= tol * max(1, |b|).
MATCHER_P(FloatsNear, expected, "") {
  if (static_cast<size_t>(arg.size()) != expected.size()) {
    *result_listener << "size " << arg.size() << " vs " << expected.size();
    return false;
  }
  for (size_t i = 0; i < expected.size(); ++i) {
    const double a = arg[static_cast<int>(i)], b = expected[i];
    if (!(std::abs(a - b) <= 1e-5 * std::max(1.0, std::abs(b)))) {
      *result_listener << "element " << i << ": " << a << " vs " << b;
      return false;
    }
  }
  return true;
}

}  // namespace vte::testing

#endif  // VTE_TESTS_SERVING_END_TO_END_FIXTURE_H_
