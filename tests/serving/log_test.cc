// Structured log lines and the rate limiter.
#include "vte/serving/log.h"

#include <gtest/gtest.h>

#include "absl/time/clock.h"

namespace vte::serving {
namespace {

TEST(LogTest, FieldsAreLogfmtWithQuotingWhereNeeded) {
  EXPECT_EQ(
      FormatLogFields("model_loaded", {{"model", "hopper"}, {"version", 3}}),
      "event=model_loaded model=hopper version=3");
  EXPECT_EQ(
      FormatLogFields(
          "request_failed",
          {{"error", "steps: 0, a \"trajectory\"\nneeds"}, {"empty", ""}}),
      "event=request_failed error=\"steps: 0, a \\\"trajectory\\\"\\nneeds\" "
      "empty=\"\"");
  EXPECT_EQ(FormatLogFields("x", {{"a", "k=v"}}), "event=x a=\"k=v\"");
}

TEST(LogRateLimiterTest, AllowsABurstThenCountsWhatItSuppressed) {
  LogRateLimiter limiter(5);
  int64_t suppressed = -1;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(limiter.Allow(&suppressed));
    EXPECT_EQ(suppressed, 0);
  }
  int refused = 0;
  for (int i = 0; i < 20; ++i) refused += limiter.Allow(&suppressed) ? 0 : 1;
  EXPECT_GE(refused, 19);
  absl::SleepFor(absl::Milliseconds(450));  // ~2 tokens back
  ASSERT_TRUE(limiter.Allow(&suppressed));
  EXPECT_GE(suppressed, 19);
  ASSERT_TRUE(limiter.Allow(&suppressed));
  EXPECT_EQ(suppressed, 0);
}

}  // namespace
}  // namespace vte::serving
