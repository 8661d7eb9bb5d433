// Tiny real bundles for tests: freshly seeded LOVE / VTE / heads (and
// optionally a conditional policy) saved and exported with ExportBundle in
// well under a second, with the modules kept for direct comparisons.
#ifndef VTE_TESTS_MODELS_BUNDLE_FIXTURE_H_
#define VTE_TESTS_MODELS_BUNDLE_FIXTURE_H_

#include <cstdint>
#include <string>

#include "vte/models/gcpc.h"
#include "vte/models/heads.h"
#include "vte/models/love.h"
#include "vte/models/vte.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte::testing {

struct TinyDims {
  std::string env_id = "Hopper-v4";
  int obs = 5;
  int act = 2;
  int skills = 4;  // LOVE codebook
  int emb = 3;     // VTE embedding
  // The manifest's heads.test_trajectories (0: no test split recorded).
  int heads_test_trajectories = 0;
};

vte::v1::LoveConfig TinyLoveConfig(const TinyDims& dims);
vte::v1::VteConfig TinyVteConfig(vte::v1::VteConfig::Input input,
                                 const TinyDims& dims);
// 2 slots x 2 dims: a 4-dim embedding.
vte::v1::GcpcConfig TinyGcpcConfig(bool use_return);

// The modules behind one exported bundle, kept for direct comparisons.
struct BundleModules {
  Love love{nullptr};
  Vte vte{nullptr};
  Gcpc gcpc{nullptr};
  Head classifier{nullptr};
  Head regressor{nullptr};
  SquashedGaussianActor policy{nullptr};
  vte::v1::ModelManifest manifest;
};

// Builds freshly seeded modules for `encoder` (with a conditional policy of
// 2 x 16 if `iq_policy`; GCPC and GCPC_NR always get one, as
// BEHAVIOUR_CLONING, and return statistics 500 +- 100), standardising
// observations with made-up statistics, saves them and exports them to
// root/name; returns the modules and sets *version. Failures are reported as
// gtest failures.
BundleModules MakeAndExportBundle(vte::v1::ModelManifest::Encoder encoder,
                                  bool iq_policy, const std::string& root,
                                  const std::string& name, int64_t* version,
                                  const TinyDims& dims = {});

}  // namespace vte::testing

#endif  // VTE_TESTS_MODELS_BUNDLE_FIXTURE_H_
