// Bundle export and load on tiny real modules (freshly seeded LOVE, VTE,
// heads and a conditional policy): the loaded bundle answers exactly as the
// modules do, Embed is padding/batching invariant, and tampered weights,
// manifests that disagree with the weights, unknown manifest fields and
// folder/version mismatches are refused with errors naming the culprit; the
// checked-in bundles of tests/testdata/models load, or are refused, the same.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/bundle/bundle_fixture.h"
#include "vte/bundle/export/bundle_export.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/models/heads.h"
#include "vte/models/love.h"
#include "vte/models/trajectory_batch.h"
#include "vte/models/vte.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/rl/conditioning_table.h"
#include "vte/serving/servable.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

constexpr int kObs = 5;
constexpr int kAct = 2;
constexpr int kSkills = 4;
constexpr int kEmb = 3;

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/bundle_test_" + name + "_" +
                        std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(d, ec);
  fs::create_directories(d);
  return d;
}

// The modules behind one exported bundle, kept for direct comparisons.
using Modules = testing::BundleModules;

const testing::TinyDims kDims{"Hopper-v4", kObs, kAct, kSkills, kEmb};

Modules MakeAndExport(ModelManifest::Encoder encoder, bool iq_policy,
                      const std::string& root, const std::string& name,
                      int64_t* version) {
  return testing::MakeAndExportBundle(encoder, iq_policy, root, name, version,
                                      kDims);
}

struct Traj {
  std::vector<float> obs, act, rewards;
  int64_t steps = 0;
  TrajectoryInput input() const { return {obs, act, steps, rewards}; }
  TrajectoryView view() const { return {obs, act, steps}; }
};

Traj RandomTraj(int64_t steps, uint64_t seed) {
  torch::manual_seed(seed);
  Traj t;
  t.steps = steps;
  auto o = torch::randn({steps, kObs});
  auto a = torch::rand({steps, kAct}) * 2 - 1;
  t.obs.assign(o.data_ptr<float>(), o.data_ptr<float>() + o.numel());
  t.act.assign(a.data_ptr<float>(), a.data_ptr<float>() + a.numel());
  auto r = torch::rand({steps}) * 3;
  t.rewards.assign(r.data_ptr<float>(), r.data_ptr<float>() + r.numel());
  return t;
}

torch::Tensor ToTensor(const std::vector<float>& v, int64_t cols) {
  return torch::tensor(v).reshape({-1, cols});
}

// Direct module calls: [mu, logvar] for `trajs`.
std::pair<torch::Tensor, torch::Tensor> DirectEmbed(
    Modules& mod, const std::vector<Traj>& trajs) {
  std::vector<TrajectoryView> views;
  for (const auto& t : trajs) views.push_back(t.view());
  torch::NoGradGuard no_grad;
  const auto b =
      PackTrajectories(views, kObs, kAct, mod.manifest.preprocessing(),
                       &mod.manifest.observation_stats());
  if (mod.gcpc) {
    // the goal input: each trajectory's return (GCPC-NR ignores it)
    std::vector<float> returns;
    for (const auto& t : trajs) {
      double sum = 0;
      for (float r : t.rewards) sum += r;
      returns.push_back(static_cast<float>(sum));
    }
    auto mu = mod.gcpc->Embed(b.obs, b.mask, torch::tensor(returns));
    return {mu, torch::zeros_like(mu)};
  }
  if (mod.manifest.encoder() == ModelManifest::SKILL_POOLING) {
    const auto s = mod.love->Extract(b);
    auto mu = SkillPoolingEmbedding(s.skill_logits, b.mask);
    return {mu, torch::zeros_like(mu)};
  }
  torch::Tensor f;
  if (mod.manifest.encoder() == ModelManifest::VTE) {
    const auto s = mod.love->Extract(b);
    f = SkillLogitFeatures(s.skill_logits, s.boundary_logits);
  } else {
    f = ObsActionFeatures(b);
  }
  const auto q = mod.vte->forward(f, b.mask);
  return {q.mu, q.logvar};
}

torch::Tensor StandardizedObs(const Modules& mod, const torch::Tensor& x) {
  const auto& s = mod.manifest.observation_stats();
  return (x -
          torch::tensor(std::vector<float>(s.mean().begin(), s.mean().end()))) /
         torch::tensor(std::vector<float>(s.std().begin(), s.std().end()));
}

std::string VersionDir(const std::string& root, const std::string& name,
                       int64_t version) {
  return root + "/" + name + "/" + std::to_string(version);
}

// Copies a bundle to root/edited/1 and lets `edit` change its manifest.
std::string EditedCopy(const std::string& src, const std::string& root,
                       const std::function<void(ModelManifest*)>& edit) {
  const std::string dst = root + "/edited/1";
  std::error_code ec;
  fs::remove_all(dst, ec);
  fs::create_directories(fs::path(dst).parent_path());
  fs::copy(src, dst, fs::copy_options::recursive);
  auto m = ReadTextProto<ModelManifest>(dst + "/manifest.pbtxt");
  EXPECT_TRUE(m.ok()) << m.status();
  edit(&*m);
  EXPECT_TRUE(WriteTextProto(dst + "/manifest.pbtxt", *m).ok());
  return dst;
}

void ExpectNear(const std::vector<float>& got, const torch::Tensor& want,
                double tol = 1e-5) {
  const auto w = want.reshape({-1}).contiguous();
  ASSERT_EQ(static_cast<int64_t>(got.size()), w.numel());
  for (size_t i = 0; i < got.size(); ++i)
    EXPECT_NEAR(got[i], w[i].item<float>(), tol) << "entry " << i;
}

class BundleTest : public ::testing::TestWithParam<ModelManifest::Encoder> {};

TEST_P(BundleTest, LoadedBundleAnswersAsTheModules) {
  const std::string root =
      FreshDir("answers_" + ModelManifest::Encoder_Name(GetParam()));
  int64_t version = 0;
  Modules mod =
      MakeAndExport(GetParam(), GetParam() == ModelManifest::SKILL_POOLING,
                    root, "hopper", &version);
  ASSERT_EQ(version, 1);
  auto bundle = LoadBundle(VersionDir(root, "hopper", 1));
  ASSERT_TRUE(bundle.ok()) << bundle.status();
  const ModelManifest& m = (*bundle)->manifest();
  EXPECT_EQ(m.name(), "hopper");
  EXPECT_EQ(m.version(), 1);
  EXPECT_FALSE(m.provenance().git_commit().empty());
  EXPECT_FALSE(m.provenance().created().empty());
  EXPECT_EQ(m.metrics().at("accuracy"), 0.5);
  ASSERT_TRUE((*bundle)->WarmUp().ok());
  const int64_t e_dim = m.embedding_dim();

  // Embed: a short and a long (cut by max_steps) trajectory
  const std::vector<Traj> trajs = {RandomTraj(5, 1), RandomTraj(17, 2)};
  std::vector<TrajectoryInput> inputs;
  for (const auto& t : trajs) inputs.push_back(t.input());
  std::vector<float> mu, logvar;
  ASSERT_TRUE((*bundle)->Embed(inputs, &mu, &logvar).ok());
  const auto [want_mu, want_logvar] = DirectEmbed(mod, trajs);
  ExpectNear(mu, want_mu);
  ExpectNear(logvar, want_logvar);

  // padding/batching: the short one alone equals it next to the long one
  std::vector<float> mu1, logvar1;
  ASSERT_TRUE((*bundle)->Embed({inputs[0]}, &mu1, &logvar1).ok());
  ASSERT_EQ(static_cast<int64_t>(mu1.size()), e_dim);
  for (int64_t d = 0; d < e_dim; ++d) {
    EXPECT_NEAR(mu1[d], mu[d], 1e-5);
    EXPECT_NEAR(logvar1[d], logvar[d], 1e-5);
  }

  // heads: the heads standardise their inputs themselves
  const auto e = ToTensor(mu, e_dim);
  std::vector<float> probs, returns;
  ASSERT_TRUE((*bundle)->Classify(mu, &probs).ok());
  torch::NoGradGuard no_grad;
  ExpectNear(probs, torch::softmax(mod.classifier->forward(e), -1));
  ASSERT_TRUE((*bundle)->PredictReturn(mu, &returns).ok());
  ExpectNear(returns, mod.regressor->forward(e), 1e-3);

  // Act: deterministic and seeded
  auto states = torch::randn({2, kObs});
  const std::vector<float> sv(states.data_ptr<float>(),
                              states.data_ptr<float>() + states.numel());
  const auto x = StandardizedObs(mod, states);
  std::vector<float> det, s1, s2, s3;
  ASSERT_TRUE((*bundle)->Act(sv, mu, true, 0, &det).ok());
  ASSERT_TRUE((*bundle)->Act(sv, mu, false, 42, &s1).ok());
  ASSERT_TRUE((*bundle)->Act(sv, mu, false, 42, &s2).ok());
  ASSERT_TRUE((*bundle)->Act(sv, mu, false, 43, &s3).ok());
  EXPECT_EQ(s1, s2);
  EXPECT_NE(s1, s3);
  at::Generator gen = at::detail::createCPUGenerator(42);
  if (m.act_policy() == ModelManifest::VTE_DECODER) {
    ExpectNear(det, mod.vte->Act(x, e, true));
    ExpectNear(s1, mod.vte->Act(x, e, false, gen));
  } else {
    const auto& es = m.embedding_stats();
    const auto z =
        (e - torch::tensor(
                 std::vector<float>(es.mean().begin(), es.mean().end()))) /
        torch::tensor(std::vector<float>(es.std().begin(), es.std().end()));
    const auto in = torch::cat({x, z}, -1);
    ExpectNear(det, mod.policy->Deterministic(in));
    ExpectNear(s1, mod.policy->forward(in, gen).action);
  }
  for (float a : s1) {
    EXPECT_GE(a, -1.0f);
    EXPECT_LE(a, 1.0f);
  }

  // bad inputs are refused, not crashed on
  Traj bad = trajs[0];
  bad.obs.pop_back();
  EXPECT_EQ((*bundle)->Embed({bad.input()}, &mu, &logvar).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*bundle)->Classify(std::vector<float>(e_dim + 1), &probs).code(),
            absl::StatusCode::kInvalidArgument);

  // rewards: GCPC needs them and reads them, every other encoder ignores them
  Traj other_rewards = trajs[0];
  for (float& r : other_rewards.rewards) r += 50.0f;
  Traj no_rewards = trajs[0];
  no_rewards.rewards.clear();
  std::vector<float> mu_other, mu_none;
  ASSERT_TRUE(
      (*bundle)->Embed({other_rewards.input()}, &mu_other, &logvar).ok());
  const absl::Status without =
      (*bundle)->Embed({no_rewards.input()}, &mu_none, &logvar);
  if (m.encoder() == ModelManifest::GCPC) {
    EXPECT_EQ(without.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(without.message().find("rewards"), std::string::npos);
    double diff = 0;
    for (int64_t d = 0; d < e_dim; ++d)
      diff = std::max<double>(diff, std::abs(mu_other[d] - mu1[d]));
    EXPECT_GT(diff, 1e-5);
  } else {
    ASSERT_TRUE(without.ok()) << without;
    for (int64_t d = 0; d < e_dim; ++d) {
      EXPECT_EQ(mu_other[d], mu1[d]);
      EXPECT_EQ(mu_none[d], mu1[d]);
    }
  }
  if (mod.gcpc) {
    EXPECT_EQ(m.act_policy(), ModelManifest::BEHAVIOUR_CLONING);
    // a GCPC model has no action decoder
    std::vector<float> ll;
    EXPECT_EQ((*bundle)->ActionLogLikelihood({inputs[0]}, mu1, &ll).code(),
              absl::StatusCode::kUnimplemented);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Encoders, BundleTest,
    ::testing::Values(ModelManifest::VTE, ModelManifest::VTE_MLP,
                      ModelManifest::SKILL_POOLING, ModelManifest::GCPC,
                      ModelManifest::GCPC_NR),
    [](const auto& info) { return ModelManifest::Encoder_Name(info.param); });

class BundleRefusalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = FreshDir("refusal");
    int64_t version = 0;
    MakeAndExport(ModelManifest::VTE, false, root_, "hopper", &version);
    good_ = VersionDir(root_, "hopper", version);
  }
  static inline std::string root_;
  static inline std::string good_;
};

TEST(GcpcBundleRefusalTest,
     ManifestDisagreeingWithTheGcpcWeightsNamesTheField) {
  const std::string root = FreshDir("gcpc_refusal");
  int64_t version = 0;
  MakeAndExport(ModelManifest::GCPC, false, root, "hopper", &version);
  const std::string good = VersionDir(root, "hopper", version);
  ASSERT_TRUE(LoadBundle(good).ok());
  struct Case {
    std::function<void(ModelManifest*)> edit;
    std::string field;
  };
  const std::vector<Case> cases = {
      {[](ModelManifest* m) { m->mutable_gcpc()->set_use_return(false); },
       "gcpc.use_return"},
      {[](ModelManifest* m) { m->set_encoder(ModelManifest::GCPC_NR); },
       "gcpc.use_return"},
      {[](ModelManifest* m) { m->clear_gcpc(); }, "gcpc must be set"},
      {[](ModelManifest* m) { m->mutable_gcpc()->set_slot_dim(3); },
       "embedding_dim"},
      {[](ModelManifest* m) {
         m->mutable_gcpc()->set_slot_dim(1);
         m->mutable_gcpc()->set_num_slots(4);
       },
       "gcpc.num_slots"},
      {[](ModelManifest* m) { m->set_act_policy(ModelManifest::VTE_DECODER); },
       "act_policy"},
      {[](ModelManifest* m) { m->mutable_files()->erase("gcpc"); },
       "files[gcpc]"},
  };
  for (const Case& c : cases) {
    const std::string dir = EditedCopy(good, root, c.edit);
    auto b = LoadBundle(dir);
    ASSERT_FALSE(b.ok()) << c.field;
    EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument)
        << b.status();
    EXPECT_NE(b.status().message().find(c.field), std::string::npos)
        << b.status();
  }
}

TEST_F(BundleRefusalTest, TamperedWeightFileIsDataLossNamingTheFile) {
  const std::string dir = EditedCopy(good_, root_, [](ModelManifest*) {});
  ASSERT_TRUE(LoadBundle(dir).ok());
  auto bytes = ReadFile(dir + "/vte.pt");
  ASSERT_TRUE(bytes.ok());
  (*bytes)[bytes->size() / 2] ^= 0x01;
  ASSERT_TRUE(WriteFileAtomically(dir + "/vte.pt", *bytes).ok());
  auto b = LoadBundle(dir);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(b.status().message().find("vte.pt"), std::string::npos)
      << b.status();
}

TEST_F(BundleRefusalTest, EmbeddingDimDisagreeingWithWeightsNamesTheField) {
  // consistent manifest (vte.embedding_dim too), weights of another size
  const std::string dir = EditedCopy(good_, root_, [](ModelManifest* m) {
    m->set_embedding_dim(kEmb + 1);
    m->mutable_vte()->set_embedding_dim(kEmb + 1);
    m->clear_embedding_stats();
  });
  auto b = LoadBundle(dir);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("embedding_dim"), std::string::npos)
      << b.status();
  // inconsistent manifest
  const std::string dir2 = EditedCopy(good_, root_, [](ModelManifest* m) {
    m->set_embedding_dim(kEmb + 1);
    m->clear_embedding_stats();
  });
  auto b2 = LoadBundle(dir2);
  ASSERT_FALSE(b2.ok());
  EXPECT_NE(b2.status().message().find("embedding_dim"), std::string::npos)
      << b2.status();
}

TEST_F(BundleRefusalTest, ObsDimDisagreeingWithWeightsNamesTheField) {
  const std::string dir = EditedCopy(good_, root_, [](ModelManifest* m) {
    m->set_obs_dim(kObs + 1);
    m->mutable_observation_stats()->add_mean(0);
    m->mutable_observation_stats()->add_std(1);
  });
  auto b = LoadBundle(dir);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("obs_dim"), std::string::npos)
      << b.status();
  // stats of the wrong size are refused too
  const std::string dir2 = EditedCopy(
      good_, root_, [](ModelManifest* m) { m->set_obs_dim(kObs + 1); });
  auto b2 = LoadBundle(dir2);
  ASSERT_FALSE(b2.ok());
  EXPECT_NE(b2.status().message().find("observation_stats"), std::string::npos)
      << b2.status();
}

TEST_F(BundleRefusalTest, UnknownManifestFieldIsRefused) {
  const std::string dir = EditedCopy(good_, root_, [](ModelManifest*) {});
  auto text = ReadFile(dir + "/manifest.pbtxt");
  ASSERT_TRUE(text.ok());
  ASSERT_TRUE(
      WriteFileAtomically(dir + "/manifest.pbtxt", *text + "\nbogus_field: 3\n")
          .ok());
  auto b = LoadBundle(dir);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("bogus_field"), std::string::npos)
      << b.status();
}

TEST_F(BundleRefusalTest, VersionMustEqualTheFolderAndFieldsMustBeSet) {
  auto b = LoadBundle(
      EditedCopy(good_, root_, [](ModelManifest* m) { m->set_version(7); }));
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("version"), std::string::npos)
      << b.status();
  b = LoadBundle(
      EditedCopy(good_, root_, [](ModelManifest* m) { m->clear_env_id(); }));
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("env_id"), std::string::npos)
      << b.status();
  b = LoadBundle(EditedCopy(good_, root_, [](ModelManifest* m) {
    m->mutable_files()->erase("classifier");
  }));
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("classifier"), std::string::npos)
      << b.status();
}

TEST_F(BundleRefusalTest, ExportNumbersVersionsAndNeverPublishesABrokenOne) {
  int64_t v2 = 0;
  MakeAndExport(ModelManifest::VTE, false, root_, "hopper", &v2);
  EXPECT_EQ(v2, 2);
  EXPECT_TRUE(fs::exists(VersionDir(root_, "hopper", 2) + "/manifest.pbtxt"));
  EXPECT_FALSE(fs::exists(VersionDir(root_, "hopper", 2) + ".tmp"));

  auto m = ReadTextProto<ModelManifest>(good_ + "/manifest.pbtxt");
  ASSERT_TRUE(m.ok());
  BundleParts parts;
  parts.manifest = *m;
  for (const auto& [role, ref] : m->files())
    parts.weight_files[role] = good_ + "/" + ref.path();
  // an existing version is immutable
  EXPECT_EQ(ExportBundle(parts, root_, "hopper", 1).status().code(),
            absl::StatusCode::kAlreadyExists);
  // a bundle that does not load is not published
  parts.weight_files.erase("regressor");
  auto v = ExportBundle(parts, root_, "hopper", 0);
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.status().message().find("regressor"), std::string::npos)
      << v.status();
  EXPECT_FALSE(fs::exists(VersionDir(root_, "hopper", 3)));
  EXPECT_FALSE(fs::exists(VersionDir(root_, "hopper", 3) + ".tmp"));
}

TEST(ActConditioningTest, EnumFirstThenThePublishedNameThenEmbedding) {
  ModelManifest m;
  EXPECT_EQ(*ActConditioningOf(m), ModelManifest::EMBEDDING);
  m.set_act_conditioning("one_hot_level");
  EXPECT_EQ(*ActConditioningOf(m), ModelManifest::ONE_HOT_LEVEL);
  m.set_act_conditioned_on(ModelManifest::EMBEDDING);
  EXPECT_EQ(*ActConditioningOf(m), ModelManifest::EMBEDDING);
  m.clear_act_conditioned_on();
  m.set_act_conditioning("level_histogram");
  auto bad = ActConditioningOf(m);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kUnimplemented);
  EXPECT_NE(bad.status().message().find("act_conditioning \"level_histogram\""),
            std::string::npos)
      << bad.status();
  EXPECT_EQ(*ParseActConditioning("one_hot_level"),
            ModelManifest::ONE_HOT_LEVEL);
  EXPECT_EQ(ParseActConditioning("onehot").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ActConditioningName(ModelManifest::ONE_HOT_LEVEL), "one_hot_level");
}

// A version published before the enum names its conditioning; it loads,
// and the loaded manifest (what exports copy) says it with the enum.
TEST(ActConditioningTest, VersionsThatNameTheirConditioningStillLoad) {
  const std::string root = FreshDir("legacy_conditioning");
  int64_t version = 0;
  MakeAndExport(ModelManifest::VTE, /*iq_policy=*/true, root, "hopper",
                &version);
  const std::string dir = VersionDir(root, "hopper", version);
  auto m = ReadTextProto<ModelManifest>(dir + "/manifest.pbtxt");
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->act_conditioned_on(), ModelManifest::EMBEDDING);
  m->clear_act_conditioned_on();
  m->set_act_conditioning("embedding");
  ASSERT_TRUE(WriteTextProto(dir + "/manifest.pbtxt", *m).ok());
  auto loaded = LoadBundle(dir);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ((*loaded)->manifest().act_conditioned_on(),
            ModelManifest::EMBEDDING);
  EXPECT_TRUE((*loaded)->manifest().act_conditioning().empty());

  m->set_act_conditioning("level_histogram");
  ASSERT_TRUE(WriteTextProto(dir + "/manifest.pbtxt", *m).ok());
  auto refused = LoadBundle(dir);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnimplemented);
  EXPECT_NE(refused.status().message().find("manifest.pbtxt: act_conditioning"),
            std::string::npos)
      << refused.status();
}

// A version folder of tests/testdata/models (its README says how each was
// exported by `vte-trainer untrained-bundle`).
std::string TestdataVersion(const std::string& model, int64_t version) {
  return absl::StrCat(VTE_SOURCE_DIR, "/tests/testdata/models/", model, "/",
                      version);
}

TEST(TestdataBundleTest, CheckedInVersionsLoadAndAnswerAsDistinctModels) {
  constexpr int64_t kSteps = 6;
  std::vector<float> obs(11 * kSteps), act(3 * kSteps);
  for (size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.3f * i);
  for (size_t i = 0; i < act.size(); ++i) act[i] = std::cos(0.7f * i);
  const TrajectoryInput input{obs, act, kSteps, {}};
  std::vector<std::vector<float>> embeddings;
  for (int64_t version : {1, 2}) {
    SCOPED_TRACE(version);
    auto bundle = LoadBundle(TestdataVersion("tiny", version));
    ASSERT_TRUE(bundle.ok()) << bundle.status();
    const ModelManifest& m = (*bundle)->manifest();
    EXPECT_EQ(m.name(), "tiny");
    EXPECT_EQ(m.version(), version);
    EXPECT_EQ(m.env_id(), "Hopper-v4");
    EXPECT_EQ(m.obs_dim(), 11);
    EXPECT_EQ(m.act_dim(), 3);
    EXPECT_EQ(m.embedding_dim(), 4);
    ASSERT_TRUE((*bundle)->WarmUp().ok());
    std::vector<float> mu, logvar, action;
    ASSERT_TRUE((*bundle)->Embed({input}, &mu, &logvar).ok());
    ASSERT_EQ(mu.size(), 4u);
    for (float x : mu) EXPECT_TRUE(std::isfinite(x));
    const std::vector<float> state(obs.begin(), obs.begin() + 11);
    ASSERT_TRUE((*bundle)->Act(state, mu, true, 0, &action).ok());
    EXPECT_EQ(action.size(), 3u);
    embeddings.push_back(mu);
  }
  // exported with torch seeds 1 and 2
  ASSERT_EQ(embeddings.size(), 2u);
  EXPECT_NE(embeddings[0], embeddings[1]);
}

// tiny/1 copied with an action box in its manifest (the weights unchanged).
std::string BoxedTinyCopy(const std::string& name, double low, double high,
                          int entries) {
  const std::string parent = ::testing::TempDir() + "/bundle_test_box_" + name;
  const std::string dst = parent + "/1";  // a version folder
  fs::remove_all(parent);
  fs::create_directories(parent);
  fs::copy(TestdataVersion("tiny", 1), dst, fs::copy_options::recursive);
  auto m = ReadTextProto<ModelManifest>(dst + "/manifest.pbtxt");
  EXPECT_TRUE(m.ok()) << m.status();
  for (int i = 0; i < entries; ++i) {
    m->add_action_low(low);
    m->add_action_high(high);
  }
  EXPECT_TRUE(WriteTextProto(dst + "/manifest.pbtxt", *m).ok());
  return dst;
}

TEST(TestdataBundleTest, ActAnswersInTheManifestsActionBox) {
  auto unit = LoadBundle(TestdataVersion("tiny", 1));
  auto boxed = LoadBundle(BoxedTinyCopy("pm2", -2.0, 2.0, 3));
  ASSERT_TRUE(unit.ok()) << unit.status();
  ASSERT_TRUE(boxed.ok()) << boxed.status();
  std::vector<float> states(11 * 4), emb(4 * 4);
  for (size_t i = 0; i < states.size(); ++i) states[i] = std::sin(0.9f * i);
  for (size_t i = 0; i < emb.size(); ++i) emb[i] = 2.0f * std::cos(1.3f * i);
  std::vector<float> a, b;
  ASSERT_TRUE((*unit)->Act(states, emb, true, 0, &a).ok());
  ASSERT_TRUE((*boxed)->Act(states, emb, true, 0, &b).ok());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_FLOAT_EQ(b[i], 2.0f * a[i]);
  // sampled actions too stay in the box
  ASSERT_TRUE((*boxed)->Act(states, emb, false, 5, &b).ok());
  for (float x : b) EXPECT_LE(std::abs(x), 2.0f);
}

TEST(TestdataBundleTest, AnActionBoxThatDoesNotFitIsRefused) {
  auto short_box = LoadBundle(BoxedTinyCopy("short", -1.0, 1.0, 2));
  ASSERT_FALSE(short_box.ok());
  EXPECT_EQ(short_box.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(short_box.status().message().find("action_low"), std::string::npos)
      << short_box.status();
  auto empty = LoadBundle(BoxedTinyCopy("empty", 1.0, 1.0, 3));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("not a finite interval"),
            std::string::npos)
      << empty.status();
}

TEST(TestdataBundleTest, BrokenManifestIsRefusedNamingTheFileAndTheField) {
  auto b = LoadBundle(TestdataVersion("broken", 1));
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("broken/1/manifest.pbtxt:10:"),
            std::string::npos)
      << b.status();
  EXPECT_NE(b.status().message().find("embeding_dim"), std::string::npos)
      << b.status();
}

}  // namespace
}  // namespace vte
