// A small but real torch-backed Bundle for the serving tests, with outputs
// simple enough to check by hand: four Linear layers on disk
// (weights.pt, digest-checked) behind the Bundle interface.
//   Embed:          [mu, logvar] = Linear(mean_t concat(x_t, a_t))
//   Classify:       softmax(Linear(e))
//   PredictReturn:  500 + 100 * Linear(e)
//   Act:            tanh(Linear(concat(x, e)) [+ 0.5 * N(0, 1) when sampled,
//                   from a generator seeded with the call's seed])
// Every method may sleep `delay_ms` first, which makes a slow model for the
// drain, deadline and queue tests; Act may sleep `act_delay_ms` more, which
// makes slow calls without slowing the repository's one validation call of
// each method by as much.
#ifndef VTE_TESTS_SERVING_TEST_BUNDLE_H_
#define VTE_TESTS_SERVING_TEST_BUNDLE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/serving/servable.h"

namespace vte::testing {

struct TestBundleSpec {
  std::string name = "hopper";
  int64_t version = 1;
  std::string env_id = "Hopper-v4";
  int obs_dim = 11;
  int act_dim = 3;
  int embedding_dim = 4;
  std::vector<std::string> level_names = {"low", "medium", "expert"};
  uint64_t seed = 1;  // of the weights
  int delay_ms =
      0;  // slept at the start of Embed, Classify, PredictReturn, Act
  int act_delay_ms = 0;     // slept at the start of Act, after delay_ms
  bool with_policy = true;  // false: Act answers FailedPrecondition
  // What the manifest says the encoder is (the weights stay the test
  // network's); GCPC makes the server require trajectory rewards.
  v1::ModelManifest::Encoder encoder = v1::ModelManifest::VTE_MLP;
};

// The spec for one of the three environments, by short name
// ("hopper", "walker2d", "halfcheetah").
TestBundleSpec SpecFor(const std::string& name, int64_t version = 1);

// Writes manifest.pbtxt and weights.pt into `dir` (created).
absl::Status WriteTestBundle(const std::string& dir,
                             const TestBundleSpec& spec);

// Writes <base>/<version>.tmp then renames it to <base>/<version>, so that
// a polling repository sees the version whole or not at all.
absl::Status PublishTestBundle(const std::string& base,
                               const TestBundleSpec& spec);

// Loads what WriteTestBundle wrote; refuses a bad manifest, a missing or
// corrupted weight file (digest) and weights of the wrong shapes.
absl::StatusOr<std::unique_ptr<Bundle>> LoadTestBundle(const std::string& dir);

}  // namespace vte::testing

#endif  // VTE_TESTS_SERVING_TEST_BUNDLE_H_
