// The model repository with real (tiny, torch-backed) bundles on disk:
// version policies, hot swap, in-flight versions, refused versions, bad
// configs, polling; and over the checked-in exported bundles of
// tests/testdata/models through the real vte::LoadBundle.
#include "vte/serving/model_repository.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <prometheus/text_serializer.h>

#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/notification.h"
#include "absl/time/time.h"
#include "tests/serving/fake_clock.h"
#include "tests/serving/test_bundle.h"
#include "tests/test_util/status_matchers.h"
#include "tests/test_util/wait_until.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte::serving {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::vte::testing::IsOk;
using ::vte::testing::LoadTestBundle;
using ::vte::testing::PublishTestBundle;
using ::vte::testing::SpecFor;
using ::vte::testing::StatusIs;
using ::vte::testing::WaitUntil;
using Kind = ModelRepository::Change::Kind;

class ModelRepositoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = ::testing::TempDir() + "/repo_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(root_);
    fs::create_directories(root_);
  }

  void WriteConfig(const std::string& text) {
    ASSERT_TRUE(WriteFileAtomically(root_ + "/models.pbtxt", text).ok());
  }
  void Publish(const std::string& model, int64_t version) {
    ASSERT_THAT(PublishTestBundle(root_ + "/" + model, SpecFor(model, version)),
                IsOk());
  }
  // Flips bytes in the middle of a version's weight file.
  void Corrupt(const std::string& model, int64_t version) {
    const std::string path =
        absl::StrCat(root_, "/", model, "/", version, "/weights.pt");
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(path) / 2));
    f.write("garbage!", 8);
  }
  absl::StatusOr<std::unique_ptr<ModelRepository>> Create(
      absl::Duration poll = absl::ZeroDuration()) {
    return ModelRepository::Create({root_, poll, &LoadTestBundle, &metrics_});
  }
  std::string Scrape() {
    return prometheus::TextSerializer().Serialize(
        metrics_.registry()->Collect());
  }

  std::string root_;
  ServingMetrics metrics_;
};

TEST_F(ModelRepositoryTest, LatestPolicyServesTheHighestVersion) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  Publish("hopper", 2);
  fs::create_directories(root_ + "/hopper/3.tmp");  // being written: ignored
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  auto latest = (*repo)->Get("hopper", 0);
  ASSERT_THAT(latest, IsOk());
  EXPECT_EQ(latest->version, 2);
  EXPECT_EQ(latest->bundle->manifest().version(), 2);
  EXPECT_THAT(
      (*repo)->Get("hopper", 1),
      StatusIs(absl::StatusCode::kNotFound,
               "model_spec.version: model 'hopper' has no available version 1 "
               "(available: 2)"));
  EXPECT_THAT(
      (*repo)->Get("walker", 0),
      StatusIs(
          absl::StatusCode::kNotFound,
          "model_spec.name: model 'walker' is not served (serving: hopper)"));
  auto list = (*repo)->List();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].latest_version, 2);
  EXPECT_EQ(list[0].env_id, "Hopper-v4");
  EXPECT_THAT(Scrape(),
              HasSubstr("vte_model_versions_loaded{model=\"hopper\"} 1"));
}

TEST_F(ModelRepositoryTest, AllPolicyServesEveryVersion) {
  WriteConfig("models { name: \"walker2d\" version_policy: \"all\" }\n");
  Publish("walker2d", 1);
  Publish("walker2d", 5);
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  EXPECT_THAT((*repo)->AvailableVersions("walker2d"),
              ::testing::ElementsAre(1, 5));
  EXPECT_EQ((*repo)->Get("walker2d", 1)->version, 1);
  EXPECT_EQ((*repo)->Get("walker2d", 0)->version, 5);
}

TEST_F(ModelRepositoryTest, NewVersionSwapsInWhileHeldVersionFinishes) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  auto held = (*repo)->Get("hopper", 0);
  ASSERT_THAT(held, IsOk());
  std::weak_ptr<const Bundle> watch = held->bundle;

  Publish("hopper", 2);
  auto changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 2u);
  EXPECT_EQ((*changes)[0].kind, Kind::kLoaded);
  EXPECT_EQ((*changes)[0].version, 2);
  EXPECT_EQ((*changes)[1].kind, Kind::kUnloaded);
  EXPECT_EQ((*changes)[1].version, 1);
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 2);

  // the request that holds version 1 still runs on it
  std::vector<float> obs(11 * 2, 0.1f), act(3 * 2, 0.2f), mu, logvar;
  TrajectoryInput t{obs, act, 2, {}};
  EXPECT_THAT(held->bundle->Embed({&t, 1}, &mu, &logvar), IsOk());
  EXPECT_EQ(mu.size(), 4u);
  EXPECT_FALSE(watch.expired());
  held = absl::NotFoundError("released");  // the last request lets go
  EXPECT_TRUE(watch.expired());
}

TEST_F(ModelRepositoryTest, AReplacedVersionAnswersCallsNamingItUntilRetired) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  FakeClock clock;
  auto repo =
      ModelRepository::Create({root_, absl::ZeroDuration(), &LoadTestBundle,
                               &metrics_, absl::Seconds(60), &clock});
  ASSERT_THAT(repo, IsOk());
  Publish("hopper", 2);
  auto changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 2u);
  EXPECT_EQ((*changes)[0].kind, Kind::kLoaded);
  EXPECT_EQ((*changes)[0].version, 2);
  EXPECT_EQ((*changes)[1].kind, Kind::kRetiring);
  EXPECT_EQ((*changes)[1].version, 1);

  // calls without a version get 2; calls pinned to 1 still get 1
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 2);
  auto pinned = (*repo)->Get("hopper", 1);
  ASSERT_THAT(pinned, IsOk());
  EXPECT_EQ(pinned->bundle->manifest().version(), 1);
  EXPECT_THAT((*repo)->AvailableVersions("hopper"),
              ::testing::ElementsAre(1, 2));
  auto list = (*repo)->List();
  ASSERT_EQ(list[0].versions.size(), 2u);
  EXPECT_TRUE(list[0].versions[0].retiring);
  EXPECT_TRUE(list[0].versions[0].available);
  EXPECT_EQ(list[0].versions[0].retire_at, clock.Now() + absl::Seconds(60));
  EXPECT_FALSE(list[0].versions[1].retiring);
  EXPECT_EQ(list[0].latest_version, 2);
  EXPECT_THAT(Scrape(),
              HasSubstr("vte_model_versions_loaded{model=\"hopper\"} 2"));
  // a reload before its time keeps it
  clock.Advance(absl::Seconds(59));
  changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  EXPECT_TRUE(changes->empty());
  EXPECT_THAT((*repo)->Get("hopper", 1), IsOk());

  // its time passes: the repository thread unloads it, and a call still
  // holding it finishes on it
  std::weak_ptr<const Bundle> watch = pinned->bundle;
  clock.Advance(absl::Seconds(2));
  EXPECT_TRUE(WaitUntil([&] { return !(*repo)->Get("hopper", 1).ok(); },
                        absl::Seconds(20)));
  EXPECT_THAT((*repo)->Get("hopper", 1),
              StatusIs(absl::StatusCode::kNotFound, "(available: 2)"));
  EXPECT_THAT((*repo)->AvailableVersions("hopper"), ::testing::ElementsAre(2));
  EXPECT_THAT(Scrape(),
              HasSubstr("vte_model_versions_loaded{model=\"hopper\"} 1"));
  EXPECT_FALSE(watch.expired());
  std::vector<float> obs(11 * 2, 0.1f), act(3 * 2, 0.2f), mu, logvar;
  TrajectoryInput t{obs, act, 2, {}};
  EXPECT_THAT(pinned->bundle->Embed({&t, 1}, &mu, &logvar), IsOk());
  pinned = absl::NotFoundError("released");
  EXPECT_TRUE(watch.expired());
}

TEST_F(ModelRepositoryTest, ARollbackServesTheRetiringVersionWithoutLoading) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  FakeClock clock;
  auto repo =
      ModelRepository::Create({root_, absl::ZeroDuration(), &LoadTestBundle,
                               &metrics_, absl::Seconds(60), &clock});
  ASSERT_THAT(repo, IsOk());
  auto first = (*repo)->Get("hopper", 0);
  ASSERT_THAT(first, IsOk());
  Publish("hopper", 2);
  ASSERT_THAT((*repo)->Reload(), IsOk());
  ASSERT_EQ((*repo)->Get("hopper", 0)->version, 2);

  // version 2 is withdrawn: 1 serves again, the same bundle; 2 is not
  // retained (nothing newer replaced it)
  fs::remove_all(root_ + "/hopper/2");
  auto changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 2u);
  EXPECT_EQ((*changes)[0].kind, Kind::kLoaded);
  EXPECT_EQ((*changes)[0].version, 1);
  EXPECT_EQ((*changes)[1].kind, Kind::kUnloaded);
  EXPECT_EQ((*changes)[1].version, 2);
  auto served = (*repo)->Get("hopper", 0);
  ASSERT_THAT(served, IsOk());
  EXPECT_EQ(served->version, 1);
  EXPECT_EQ(served->bundle.get(), first->bundle.get());
  EXPECT_FALSE((*repo)->Get("hopper", 2).ok());
  EXPECT_FALSE((*repo)->List()[0].versions[0].retiring);
}

TEST_F(ModelRepositoryTest, BrokenVersionIsRefusedAndThePreviousKeepsServing) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  Publish("hopper", 2);
  Corrupt("hopper", 2);
  auto changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 1u);
  EXPECT_EQ((*changes)[0].kind, Kind::kFailed);
  EXPECT_THAT((*changes)[0].error, HasSubstr("digest"));
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 1);
  EXPECT_THAT(Scrape(),
              HasSubstr("vte_model_load_failures_total{model=\"hopper\"} 1"));
  auto list = (*repo)->List();
  ASSERT_EQ(list[0].versions.size(), 2u);
  EXPECT_FALSE(list[0].versions[1].available);
  EXPECT_THAT(list[0].versions[1].error, HasSubstr("digest"));

  // not retried while the folder is unchanged
  changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  EXPECT_TRUE(changes->empty());
  EXPECT_THAT(Scrape(),
              HasSubstr("vte_model_load_failures_total{model=\"hopper\"} 1"));

  // repaired in place: retried and swapped in
  fs::remove_all(root_ + "/hopper/2");
  Publish("hopper", 2);
  changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 2u);
  EXPECT_EQ((*changes)[0].kind, Kind::kLoaded);
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 2);
}

TEST_F(ModelRepositoryTest, BrokenLatestAtStartFallsBackToTheNextVersion) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  Publish("hopper", 2);
  ASSERT_TRUE(
      WriteFileAtomically(root_ + "/hopper/2/manifest.pbtxt", "obs_dim: \"x\"")
          .ok());
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 1);
}

TEST_F(ModelRepositoryTest, ManifestOfAnotherModelIsRefused) {
  WriteConfig("models { name: \"hopper\" }\n");
  ASSERT_THAT(PublishTestBundle(root_ + "/hopper", SpecFor("walker2d", 1)),
              IsOk());
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  EXPECT_THAT((*repo)->Get("hopper", 0), StatusIs(absl::StatusCode::kNotFound,
                                                  "has no available version"));
  auto list = (*repo)->List();
  ASSERT_EQ(list[0].versions.size(), 1u);
  EXPECT_THAT(
      list[0].versions[0].error,
      HasSubstr("manifest.name 'walker2d' does not match the model 'hopper'"));
}

TEST_F(ModelRepositoryTest, BadConfigFailsCreateAndIsIgnoredLater) {
  WriteConfig("models { name: \"hopper\" polcy: \"latest\" }\n");
  EXPECT_THAT(Create(),
              StatusIs(absl::StatusCode::kInvalidArgument, "models.pbtxt:1:"));
  WriteConfig("models { name: \"hopper\" version_policy: \"newest\" }\n");
  EXPECT_THAT(Create(), StatusIs(absl::StatusCode::kInvalidArgument,
                                 "models[0].version_policy: 'newest'"));
  WriteConfig("models { name: \"a b\" }\n");
  EXPECT_THAT(Create(),
              StatusIs(absl::StatusCode::kInvalidArgument, "models[0].name"));
  WriteConfig("models { name: \"hopper\" }\nmodels { name: \"hopper\" }\n");
  EXPECT_THAT(Create(),
              StatusIs(absl::StatusCode::kInvalidArgument, "appears twice"));

  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  WriteConfig("models { name: ");
  EXPECT_THAT((*repo)->Reload(),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       "previous configuration keeps serving"));
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 1);
}

TEST_F(ModelRepositoryTest, ModelsAddedAndRemovedWithTheConfig) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  Publish("halfcheetah", 3);
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  EXPECT_FALSE((*repo)->HasModel("halfcheetah"));
  WriteConfig("models { name: \"halfcheetah\" base_path: \"halfcheetah\" }\n");
  auto changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 2u);
  EXPECT_EQ((*changes)[0].model, "halfcheetah");
  EXPECT_EQ((*changes)[0].kind, Kind::kLoaded);
  EXPECT_EQ((*changes)[1].model, "hopper");
  EXPECT_EQ((*changes)[1].kind, Kind::kUnloaded);
  EXPECT_EQ((*repo)->Get("halfcheetah", 0)->version, 3);
  EXPECT_FALSE((*repo)->HasModel("hopper"));
}

// A model listed before its folder exists (walker2d before its bundle ships)
// is reported once, not at every poll interval, and again once it is there.
TEST_F(ModelRepositoryTest, MissingModelFolderIsLoggedOncePerChange) {
  WriteConfig("models { name: \"hopper\" }\nmodels { name: \"walker2d\" }\n");
  Publish("hopper", 1);
  ::testing::internal::CaptureStderr();
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  for (int i = 0; i < 3; ++i) ASSERT_THAT((*repo)->Reload(), IsOk());
  std::string logs = ::testing::internal::GetCapturedStderr();
  auto count = [](const std::string& text, const std::string& what) {
    int n = 0;
    for (size_t at = text.find(what); at != std::string::npos;
         at = text.find(what, at + what.size()))
      ++n;
    return n;
  };
  EXPECT_EQ(count(logs, "event=model_folder_unreadable"), 1) << logs;
  EXPECT_THAT(logs, HasSubstr("model=walker2d"));

  Publish("walker2d", 2);
  ::testing::internal::CaptureStderr();
  auto changes = (*repo)->Reload();
  fs::remove_all(root_ + "/walker2d");
  ASSERT_THAT((*repo)->Reload(), IsOk());
  logs = ::testing::internal::GetCapturedStderr();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 1u);
  EXPECT_EQ((*changes)[0].kind, Kind::kLoaded);
  EXPECT_EQ(count(logs, "event=model_folder_unreadable"), 1) << logs;
}

TEST_F(ModelRepositoryTest, PollingPicksUpANewVersionAndReloadAsyncAnswers) {
  WriteConfig("models { name: \"hopper\" }\n");
  Publish("hopper", 1);
  auto repo = Create(absl::Milliseconds(50));
  ASSERT_THAT(repo, IsOk());
  Publish("hopper", 2);
  WaitUntil([&] { return (*repo)->Get("hopper", 0)->version == 2; },
            absl::Seconds(20));
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 2);

  Publish("hopper", 3);
  absl::Notification done;
  (*repo)->ReloadAsync(
      [&](absl::StatusOr<std::vector<ModelRepository::Change>> c) {
        EXPECT_THAT(c, IsOk());
        done.Notify();
      });
  ASSERT_TRUE(done.WaitForNotificationWithTimeout(absl::Seconds(20)));
  EXPECT_EQ((*repo)->Get("hopper", 0)->version, 3);
  (*repo)->Stop();
  absl::Notification refused;
  (*repo)->ReloadAsync(
      [&](absl::StatusOr<std::vector<ModelRepository::Change>> c) {
        EXPECT_THAT(c, StatusIs(absl::StatusCode::kUnavailable, "stopped"));
        refused.Notify();
      });
  EXPECT_TRUE(refused.HasBeenNotified());
}

TEST(ValidateBundleTest, AcceptsTheTestBundleAndRefusesAWrongVersion) {
  const std::string dir = ::testing::TempDir() + "/validate_bundle/7";
  fs::remove_all(dir);
  ASSERT_THAT(vte::testing::WriteTestBundle(dir, SpecFor("hopper", 7)), IsOk());
  auto b = LoadTestBundle(dir);
  ASSERT_THAT(b, IsOk());
  EXPECT_THAT(ValidateBundle(**b, "hopper", 7), IsOk());
  EXPECT_THAT(ValidateBundle(**b, "hopper", 8),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "manifest.version 7 does not match the folder 8"));
}

// Act's answer must lie in the manifest's action box (Pusher's is [-2, 2]),
// not in a fixed [-1, 1].
TEST(ValidateBundleTest, ChecksActionsAgainstTheManifestsActionBox) {
  const std::string dir = ::testing::TempDir() + "/validate_box/1";
  fs::remove_all(dir);
  ASSERT_THAT(vte::testing::WriteTestBundle(dir, SpecFor("hopper", 1)), IsOk());
  auto with_box = [&](double bound) -> absl::Status {
    auto m = ReadTextProto<v1::ModelManifest>(dir + "/manifest.pbtxt");
    if (!m.ok()) return m.status();
    m->clear_action_low();
    m->clear_action_high();
    for (int i = 0; i < m->act_dim(); ++i) {
      m->add_action_low(-bound);
      m->add_action_high(bound);
    }
    if (auto s = WriteTextProto(dir + "/manifest.pbtxt", *m); !s.ok()) return s;
    auto b = LoadTestBundle(dir);
    if (!b.ok()) return b.status();
    return ValidateBundle(**b, "hopper", 1);
  };
  EXPECT_THAT(with_box(2.0), IsOk());
  EXPECT_THAT(with_box(1e-6),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "outside the manifest's action box [-1e-06, 1e-06]"));
}

// tests/testdata/models (its README says how it was made): "tiny" versions
// 1 and 2 exported by `vte-trainer untrained-bundle`, and "broken" version 1
// whose manifest.pbtxt misspells embedding_dim as embeding_dim.
std::string TestdataModels() {
  return std::string(VTE_SOURCE_DIR) + "/tests/testdata/models";
}

// The state of `model` in `repo`'s List (an empty state if it is not there).
ModelRepository::ModelState StateOf(const ModelRepository& repo,
                                    const std::string& model) {
  for (ModelRepository::ModelState& m : repo.List()) {
    if (m.name == model) return m;
  }
  return {};
}

TEST(TestdataRepositoryTest, ServesTheHighestExportedVersionAndRefusesBroken) {
  ServingMetrics metrics;
  auto repo = ModelRepository::Create(
      {TestdataModels(), absl::ZeroDuration(), &vte::LoadBundle, &metrics});
  ASSERT_THAT(repo, IsOk());
  auto tiny = (*repo)->Get("tiny", 0);
  ASSERT_THAT(tiny, IsOk());
  EXPECT_EQ(tiny->version, 2);
  EXPECT_EQ(tiny->bundle->manifest().name(), "tiny");
  EXPECT_EQ(tiny->bundle->manifest().version(), 2);
  EXPECT_EQ(tiny->bundle->manifest().env_id(), "Hopper-v4");
  EXPECT_THAT((*repo)->AvailableVersions("tiny"), ::testing::ElementsAre(2));

  EXPECT_THAT((*repo)->Get("broken", 0),
              StatusIs(absl::StatusCode::kNotFound,
                       "model 'broken' has no available version"));
  const ModelRepository::ModelState broken = StateOf(**repo, "broken");
  ASSERT_EQ(broken.versions.size(), 1u);
  EXPECT_EQ(broken.versions[0].version, 1);
  EXPECT_FALSE(broken.versions[0].available);
  EXPECT_THAT(broken.versions[0].error, HasSubstr("broken/1/manifest.pbtxt:"));
  EXPECT_THAT(broken.versions[0].error, HasSubstr("embeding_dim"));
  EXPECT_THAT(
      prometheus::TextSerializer().Serialize(metrics.registry()->Collect()),
      HasSubstr("vte_model_load_failures_total{model=\"broken\"} 1"));
}

// A copy of tests/testdata/models to change: the "all" policy and a broken
// manifest published as a new version of a served model.
class TestdataCopyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = ::testing::TempDir() + "/testdata_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(root_);
    fs::copy(TestdataModels(), root_, fs::copy_options::recursive);
  }
  absl::StatusOr<std::unique_ptr<ModelRepository>> Create() {
    return ModelRepository::Create(
        {root_, absl::ZeroDuration(), &vte::LoadBundle, nullptr});
  }
  std::string root_;
};

TEST_F(TestdataCopyTest, AllPolicyLoadsBothExportedVersions) {
  ASSERT_THAT(WriteFileAtomically(
                  root_ + "/models.pbtxt",
                  "models { name: \"tiny\" version_policy: \"all\" }\n"),
              IsOk());
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  EXPECT_THAT((*repo)->AvailableVersions("tiny"), ::testing::ElementsAre(1, 2));
  for (int64_t version : {1, 2}) {
    auto ref = (*repo)->Get("tiny", version);
    ASSERT_THAT(ref, IsOk());
    EXPECT_EQ(ref->bundle->manifest().version(), version);
  }
}

TEST_F(TestdataCopyTest, BrokenManifestAsANewVersionLosesNothingLoaded) {
  auto repo = Create();
  ASSERT_THAT(repo, IsOk());
  auto held = (*repo)->Get("tiny", 0);
  ASSERT_THAT(held, IsOk());
  ASSERT_EQ(held->version, 2);

  // tiny/3 arrives with the broken manifest
  fs::create_directories(root_ + "/tiny/3");
  fs::copy_file(root_ + "/broken/1/manifest.pbtxt",
                root_ + "/tiny/3/manifest.pbtxt");
  auto changes = (*repo)->Reload();
  ASSERT_THAT(changes, IsOk());
  ASSERT_EQ(changes->size(), 1u);  // broken/1 is not retried: unchanged
  EXPECT_EQ((*changes)[0].model, "tiny");
  EXPECT_EQ((*changes)[0].version, 3);
  EXPECT_EQ((*changes)[0].kind, Kind::kFailed);
  EXPECT_THAT((*changes)[0].error, HasSubstr("tiny/3/manifest.pbtxt:"));
  EXPECT_THAT((*changes)[0].error, HasSubstr("embeding_dim"));

  // the version that served keeps serving, the same loaded bundle
  auto served = (*repo)->Get("tiny", 0);
  ASSERT_THAT(served, IsOk());
  EXPECT_EQ(served->version, 2);
  EXPECT_EQ(served->bundle.get(), held->bundle.get());
  EXPECT_THAT((*repo)->AvailableVersions("tiny"), ::testing::ElementsAre(2));
  std::vector<float> obs(11 * 3, 0.1f), act(3 * 3, 0.2f), mu, logvar;
  TrajectoryInput t{obs, act, 3, {}};
  EXPECT_THAT(served->bundle->Embed({&t, 1}, &mu, &logvar), IsOk());
  EXPECT_EQ(mu.size(), 4u);
  const ModelRepository::ModelState tiny = StateOf(**repo, "tiny");
  EXPECT_EQ(tiny.latest_version, 2);
  ASSERT_FALSE(tiny.versions.empty());
  EXPECT_EQ(tiny.versions.back().version, 3);
  EXPECT_FALSE(tiny.versions.back().available);
}

}  // namespace
}  // namespace vte::serving
