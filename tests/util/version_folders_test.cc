// Only folders named by a version number count, in numeric (not name) order;
// files, partial exports and names too long for int64_t are passed over.
#include "vte/util/version_folders.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace vte {
namespace {

namespace fs = std::filesystem;

class VersionFoldersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = ::testing::TempDir() + "/version_folders_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() +
            "_" + std::to_string(::getpid());
    fs::remove_all(base_);
    fs::create_directories(base_);
  }
  void TearDown() override { fs::remove_all(base_); }
  std::string base_;
};

TEST_F(VersionFoldersTest, NumberedFoldersInNumericOrder) {
  for (const char* name : {"10", "2", "9", "0", "007", "3.tmp", "tmp", "-4",
                           "+5", "1234567890123456789"}) {
    fs::create_directories(base_ + "/" + name);
  }
  std::ofstream(base_ + "/11") << "a file, not a version";
  auto folders = ListVersionFolders(base_);
  ASSERT_TRUE(folders.ok()) << folders.status();
  std::vector<int64_t> versions;
  for (const VersionFolder& f : *folders) versions.push_back(f.version);
  EXPECT_EQ(versions, (std::vector<int64_t>{2, 7, 9, 10}));
  EXPECT_EQ(folders->back().path, base_ + "/10");
  EXPECT_EQ((*folders)[1].path, base_ + "/007");
}

TEST_F(VersionFoldersTest, EmptyBaseHasNoVersions) {
  auto folders = ListVersionFolders(base_);
  ASSERT_TRUE(folders.ok()) << folders.status();
  EXPECT_TRUE(folders->empty());
}

TEST_F(VersionFoldersTest, MissingBaseIsNotFoundAndNamesIt) {
  auto folders = ListVersionFolders(base_ + "/absent");
  EXPECT_EQ(folders.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(folders.status().message().find(base_ + "/absent"),
            std::string::npos);
}

TEST(RepositoryOfVersionTest, TheBaseOneAndTheRootTwoLevelsUp) {
  EXPECT_EQ(RepositoryOfVersion("models/hopper/3"), "models");
  EXPECT_EQ(RepositoryOfVersion("artifacts/baselines/hopper-gcpc/1/"),
            "artifacts/baselines");
  EXPECT_EQ(RepositoryOfVersion("/abs/./models/walker2d/2"), "/abs/models");
  EXPECT_EQ(RepositoryOfVersion("hopper/3"), ".");
  EXPECT_EQ(ModelBaseOfVersion("models/hopper/3/"), "models/hopper");
  EXPECT_EQ(ModelBaseOfVersion("3"), ".");
}

}  // namespace
}  // namespace vte
