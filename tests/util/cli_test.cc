#include "vte/util/cli.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vte {
namespace {

using ::testing::HasSubstr;

TEST(FlagSetTest, ParsesTypedFlagsInBothSpellings) {
  std::string s = "a";
  int64_t n = 1;
  double x = 0.5;
  bool b = false;
  FlagSet f;
  f.String("name", &s, "");
  f.Int("count", &n, "");
  f.Double("rate", &x, "");
  f.Bool("verbose", &b, "");
  std::vector<std::string> pos;
  ASSERT_TRUE(f.Parse({"--name=xyz", "--count", "42", "pos1", "--rate=2.5",
                       "--verbose"},
                      &pos)
                  .ok());
  EXPECT_EQ(s, "xyz");
  EXPECT_EQ(n, 42);
  EXPECT_EQ(x, 2.5);
  EXPECT_TRUE(b);
  EXPECT_EQ(pos, std::vector<std::string>{"pos1"});
  EXPECT_TRUE(f.WasSet("count"));
  ASSERT_TRUE(f.Parse({"--noverbose"}).ok());
  EXPECT_FALSE(b);
}

TEST(FlagSetTest, RefusesUnknownFlagsAndBadValuesNamingTheFlag) {
  int64_t n = 1;
  FlagSet f;
  f.Int("count", &n, "");
  auto unknown = f.Parse({"--cuont=3"});
  EXPECT_EQ(unknown.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(unknown.message(), HasSubstr("--cuont"));
  auto bad = f.Parse({"--count=three"});
  EXPECT_THAT(bad.message(), HasSubstr("--count"));
  EXPECT_THAT(bad.message(), HasSubstr("three"));
  EXPECT_THAT(f.Parse({"--count"}).message(), HasSubstr("needs a value"));
  EXPECT_THAT(f.Parse({"stray"}).message(), HasSubstr("stray"));
  EXPECT_EQ(n, 1);
}

}  // namespace
}  // namespace vte
