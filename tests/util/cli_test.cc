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

TEST(FlagSetTest, RequireRefusesMissingAndEmptyFlagsNamingThem) {
  std::string bundle, dataset, out;
  int64_t batch = 32;
  FlagSet f;
  f.String("bundle", &bundle, "");
  f.String("dataset", &dataset, "");
  f.String("out", &out, "");
  f.Int("batch", &batch, "");
  f.Require("bundle", "dataset", "out");
  f.Require("batch");
  const absl::Status none = f.Parse({});
  EXPECT_EQ(none.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(none.message(), "--bundle, --dataset and --out are required");

  FlagSet g;
  g.String("bundle", &bundle, "");
  g.String("dataset", &dataset, "");
  g.Require("bundle", "dataset");
  const absl::Status one = g.Parse({"--bundle=b"});
  EXPECT_EQ(one.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(one.message(), "--dataset is required");
  // an empty string does not count as given
  const absl::Status empty = g.Parse({"--bundle=b", "--dataset="});
  EXPECT_EQ(empty.message(), "--dataset is required");
}

TEST(FlagSetTest, RequireAcceptsEveryRequiredFlagGiven) {
  std::string bundle, dataset;
  int64_t batch = 32;
  FlagSet f;
  f.String("bundle", &bundle, "");
  f.String("dataset", &dataset, "");
  f.Int("batch", &batch, "");
  f.Require("bundle", "dataset");
  f.Require("batch");
  ASSERT_TRUE(f.Parse({"--bundle", "b", "--dataset=d", "--batch=8"}).ok());
  EXPECT_EQ(bundle, "b");
  EXPECT_EQ(dataset, "d");
  EXPECT_EQ(batch, 8);

  // a non-string flag given at its default value still counts as given
  FlagSet g;
  int64_t n = 0;
  g.Int("n", &n, "");
  g.Require("n");
  EXPECT_THAT(g.Parse({}).message(), HasSubstr("--n is required"));
  EXPECT_TRUE(g.Parse({"--n=0"}).ok());
}

TEST(FlagSetTest, RequireOneOfWantsExactlyOne) {
  std::string env, config;
  FlagSet f;
  f.String("env", &env, "");
  f.String("config", &config, "");
  f.RequireOneOf("env", "config");
  const absl::Status none = f.Parse({});
  EXPECT_EQ(none.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(none.message(), "one of --env or --config is required");
  EXPECT_TRUE(f.Parse({"--env=hopper"}).ok());
  EXPECT_EQ(env, "hopper");

  FlagSet g;
  g.String("env", &env, "");
  g.String("config", &config, "");
  g.RequireOneOf("env", "config");
  const absl::Status both = g.Parse({"--env=hopper", "--config=c.pbtxt"});
  EXPECT_EQ(both.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(both.message(), "only one of --env or --config may be given");

  FlagSet h;
  std::string a, b, c;
  h.String("a", &a, "");
  h.String("b", &b, "");
  h.String("c", &c, "");
  h.RequireOneOf("a", "b", "c");
  EXPECT_EQ(h.Parse({"--b="}).message(), "one of --a, --b or --c is required");
  EXPECT_TRUE(h.Parse({"--c=x"}).ok());
}

TEST(FlagSetTest, RequirementsAreCheckedAfterTheFlagErrors) {
  std::string out;
  int64_t n = 1;
  FlagSet f;
  f.String("out", &out, "");
  f.Int("count", &n, "");
  f.Require("out");
  // the malformed flag is named, not the missing one
  EXPECT_THAT(f.Parse({"--count=three"}).message(), HasSubstr("--count"));
  EXPECT_THAT(f.Parse({"--cuont=3"}).message(), HasSubstr("--cuont"));
}

TEST(FlagSetTest, RequiringAnUnregisteredFlagIsAnInternalError) {
  FlagSet f;
  f.Require("nope");
  const absl::Status s = f.Parse({});
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  EXPECT_THAT(s.message(), HasSubstr("--nope"));
}

TEST(ParseCommandFlagsTest, HelpWinsOverMissingRequiredFlags) {
  std::string out;
  FlagSet f;
  f.String("out", &out, "output folder");
  f.Require("out");
  ::testing::internal::CaptureStdout();
  const int rc = ParseCommandFlags("prog cmd", "--out DIR", {"--help"}, f);
  const std::string help = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 0);
  EXPECT_THAT(help, HasSubstr("--out"));
}

TEST(ParseCommandFlagsTest, AMissingRequiredFlagIsOneErrorLineAndExitTwo) {
  std::string out;
  FlagSet f;
  f.String("out", &out, "output folder");
  f.Require("out");
  ::testing::internal::CaptureStderr();
  const int rc = ParseCommandFlags("prog cmd", "--out DIR", {}, f);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, 2);
  EXPECT_EQ(err, "prog cmd: --out is required\n");
}

TEST(PrintCommandErrorTest, PrintsOneLineAndReturnsTheExitCode) {
  ::testing::internal::CaptureStderr();
  const int rc = PrintCommandError("prog cmd", "it broke", 7);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "prog cmd: it broke\n");
  EXPECT_EQ(rc, 7);
}

}  // namespace
}  // namespace vte
