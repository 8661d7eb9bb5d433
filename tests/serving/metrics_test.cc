// The Prometheus families, labels and the cardinality guard.
#include "vte/serving/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <prometheus/text_serializer.h>

namespace vte::serving {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string Scrape(const ServingMetrics& m) {
  return prometheus::TextSerializer().Serialize(m.registry()->Collect());
}

TEST(ServingMetricsTest, CountsRequestsByMethodModelAndCode) {
  ServingMetrics m;
  m.AddModel("hopper");
  for (int i = 0; i < 3; ++i) {
    m.RecordRequest(Rpc::kAct, "hopper", absl::StatusCode::kOk,
                    absl::Microseconds(300));
  }
  m.RecordRequest(Rpc::kEmbed, "hopper", absl::StatusCode::kInvalidArgument,
                  absl::Milliseconds(2));
  m.RecordRequest(Rpc::kAct, "no-such-model", absl::StatusCode::kNotFound,
                  absl::Microseconds(50));
  m.RecordRequest(Rpc::kListModels, "", absl::StatusCode::kOk,
                  absl::Microseconds(50));
  const std::string text = Scrape(m);
  EXPECT_THAT(
      text,
      HasSubstr(
          "vte_requests_total{code=\"OK\",method=\"Act\",model=\"hopper\"} 3"));
  EXPECT_THAT(
      text,
      HasSubstr("vte_requests_total{code=\"INVALID_ARGUMENT\",method=\"Embed\","
                "model=\"hopper\"} 1"));
  EXPECT_THAT(text,
              HasSubstr("vte_requests_total{code=\"NOT_FOUND\",method=\"Act\","
                        "model=\"_unknown\"} 1"));
  EXPECT_THAT(text, HasSubstr("model=\"_none\""));
  EXPECT_THAT(text, Not(HasSubstr("no-such-model")));
  EXPECT_THAT(text,
              HasSubstr("vte_request_duration_seconds_count{method=\"Act\","
                        "model=\"hopper\"} 3"));
}

TEST(ServingMetricsTest, InferenceQueueAndModelFamilies) {
  ServingMetrics m;
  m.RecordInference(Rpc::kAct, 12, 3, absl::Microseconds(80));
  m.RecordQueueWait(absl::Microseconds(20));
  m.SetQueueDepth(4);
  m.SetLoadedVersions("walker2d", 2);
  m.CountLoad("walker2d");
  m.CountLoadFailure("walker2d");
  const std::string text = Scrape(m);
  EXPECT_THAT(text, HasSubstr("vte_batch_size_sum{method=\"Act\"} 12"));
  EXPECT_THAT(text, HasSubstr("vte_batch_calls_sum{method=\"Act\"} 3"));
  EXPECT_THAT(
      text,
      HasSubstr("vte_inference_duration_seconds_count{method=\"Act\"} 1"));
  EXPECT_THAT(text, HasSubstr("vte_queue_wait_seconds_count 1"));
  EXPECT_THAT(text, HasSubstr("vte_queue_depth 4"));
  EXPECT_THAT(text,
              HasSubstr("vte_model_versions_loaded{model=\"walker2d\"} 2"));
  EXPECT_THAT(text, HasSubstr("vte_model_loads_total{model=\"walker2d\"} 1"));
  EXPECT_THAT(text,
              HasSubstr("vte_model_load_failures_total{model=\"walker2d\"} 1"));
}

}  // namespace
}  // namespace vte::serving
