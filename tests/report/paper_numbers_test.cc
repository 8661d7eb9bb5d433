// configs/paper_numbers.pbtxt parses, holds the figures docs/method.md
// section 7 states, and a malformed copy is refused naming the entry.
#include "vte/report/paper_numbers.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "tests/test_util/status_matchers.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

using ::vte::testing::IsOk;
using ::vte::testing::StatusIs;

const std::string& Shipped() {
  static const std::string path =
      std::string(VTE_SOURCE_DIR) + "/" + kPaperNumbersPath;
  return path;
}

TEST(PaperNumbersTest, TheShippedFileHoldsThePapersFigures) {
  auto paper = ReadPaperNumbers(Shipped());
  ASSERT_THAT(paper, IsOk());
  const auto* hopper = PaperFiguresFor(*paper, "Hopper-v4");
  ASSERT_NE(hopper, nullptr);
  ASSERT_EQ(hopper->level_returns_size(), 3);
  EXPECT_EQ(hopper->level_returns(2).mean(), 3207);
  const auto* vte = PaperFiguresFor(*hopper, "vte");
  ASSERT_NE(vte, nullptr);
  EXPECT_DOUBLE_EQ(vte->regression_error_pct(), 3.1);
  EXPECT_DOUBLE_EQ(vte->imitation_error_pct().mean(), 0.9);
  const auto* walker = PaperFiguresFor(*paper, "Walker2d-v4");
  ASSERT_NE(walker, nullptr);
  EXPECT_EQ(walker->level_returns(0).std(), 43);
  // a figure the paper does not give stays unset
  const auto* gcpc = PaperFiguresFor(*walker, "gcpc");
  ASSERT_NE(gcpc, nullptr);
  EXPECT_FALSE(gcpc->has_accuracy_pct());
  for (const char* id : {"Pusher-v4", "HumanoidStandup-v4", "HalfCheetah-v4"})
    EXPECT_NE(PaperFiguresFor(*paper, id), nullptr) << id;
  EXPECT_EQ(PaperFiguresFor(*paper, "Ant-v4"), nullptr);
}

TEST(PaperNumbersTest, ARepeatedEntryIsRefusedByName) {
  const std::string path = ::testing::TempDir() + "/paper_numbers_" +
                           std::to_string(getpid()) + ".pbtxt";
  ASSERT_THAT(WriteFileAtomically(
                  path,
                  "envs { env_id: \"Hopper-v4\" methods { method: \"vte\" } "
                  "methods { method: \"vte\" } }\n"),
              IsOk());
  EXPECT_THAT(ReadPaperNumbers(path),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "method \"vte\" is empty or repeated"));
  ASSERT_THAT(WriteFileAtomically(path,
                                  "envs { env_id: \"Hopper-v4\" } "
                                  "envs { env_id: \"Hopper-v4\" }\n"),
              IsOk());
  EXPECT_THAT(
      ReadPaperNumbers(path),
      StatusIs(absl::StatusCode::kInvalidArgument, "env_id \"Hopper-v4\""));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace vte
