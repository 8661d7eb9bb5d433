// Structured log lines and the rate limiter.
#include "vte/serving/log.h"

#include <gtest/gtest.h>

#include "absl/time/time.h"
#include "tests/serving/fake_clock.h"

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
  FakeClock clock;
  LogRateLimiter limiter(5, &clock);
  int64_t suppressed = -1;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(limiter.Allow(&suppressed));
    EXPECT_EQ(suppressed, 0);
  }
  int refused = 0;
  for (int i = 0; i < 20; ++i) refused += limiter.Allow(&suppressed) ? 0 : 1;
  EXPECT_EQ(refused, 20);
  clock.Advance(absl::Milliseconds(450));  // 2.25 tokens back
  ASSERT_TRUE(limiter.Allow(&suppressed));
  EXPECT_EQ(suppressed, 20);
  ASSERT_TRUE(limiter.Allow(&suppressed));
  EXPECT_EQ(suppressed, 0);
  EXPECT_FALSE(limiter.Allow(&suppressed));
}

TEST(LogRateLimiterTest, RefillsAtTheRateAndNeverBeyondTheBurst) {
  FakeClock clock;
  LogRateLimiter limiter(4, &clock);
  int64_t suppressed = 0;
  // idle for a minute: still only a burst of 4
  clock.Advance(absl::Minutes(1));
  int allowed = 0;
  for (int i = 0; i < 10; ++i) allowed += limiter.Allow(&suppressed) ? 1 : 0;
  EXPECT_EQ(allowed, 4);
  // a token every 250 ms
  clock.Advance(absl::Milliseconds(240));
  EXPECT_FALSE(limiter.Allow(&suppressed));
  clock.Advance(absl::Milliseconds(20));
  ASSERT_TRUE(limiter.Allow(&suppressed));
  EXPECT_EQ(suppressed, 7);
}

}  // namespace
}  // namespace vte::serving
