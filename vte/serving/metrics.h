// The server's Prometheus metrics (prometheus-cpp). Families are built once
// in the constructor and per-label metrics are cached, so recording a
// request costs a hash lookup and a few atomic adds.
//
// clang-format off
//   vte_requests_total{method,model,code}          counter
//   vte_request_duration_seconds{method,model}     histogram, arrival to reply
//   vte_inference_duration_seconds{method}         histogram, one forward pass
//   vte_queue_wait_seconds                         histogram, queued to picked up
//   vte_queue_depth                                gauge, calls waiting
//   vte_batch_size{method}                         histogram, rows per forward pass
//   vte_batch_calls{method}                        histogram, calls per forward pass
//   vte_model_versions_loaded{model}               gauge
//   vte_model_loads_total{model}                   counter, versions loaded
//   vte_model_load_failures_total{model}           counter, versions refused
//   vte_streams_open                               gauge, StreamEmbed streams
//   vte_streams_closed_total{reason}               counter: completed, cancelled,
//                                                  idle_timeout,
//                                                  first_message_timeout,
//                                                  refused, error
//   vte_stream_updates_total                       counter, updates sent
// clang-format on
//
// The `model` label only takes names from models.pbtxt (others are recorded
// as "_unknown", calls that name no model as "_none"), so clients cannot
// blow up the label cardinality.
//
// Thread-safe.
#ifndef VTE_SERVING_METRICS_H_
#define VTE_SERVING_METRICS_H_

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "vte/serving/rpc.h"

namespace vte::serving {

// The canonical code name, e.g. "INVALID_ARGUMENT".
absl::string_view StatusCodeName(absl::StatusCode code);

class ServingMetrics {
 public:
  ServingMetrics();
  ServingMetrics(const ServingMetrics&) = delete;
  ServingMetrics& operator=(const ServingMetrics&) = delete;

  // The registry to expose (MetricsHttpServer serves it).
  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }

  // Declares a model name valid as a label value (from models.pbtxt).
  void AddModel(absl::string_view model);

  // One finished request: counted by code, its latency observed.
  void RecordRequest(Rpc rpc, absl::string_view model, absl::StatusCode code,
                     absl::Duration latency);
  // One forward pass of `rows` rows merged from `calls` calls.
  void RecordInference(Rpc rpc, int64_t rows, int64_t calls,
                       absl::Duration compute);
  void RecordQueueWait(absl::Duration wait);
  void SetQueueDepth(int64_t depth);

  // StreamEmbed: open streams, a stream's end (`reason` as listed above),
  // an update sent.
  void SetOpenStreams(int64_t streams);
  void CountStreamClosed(absl::string_view reason);
  void CountStreamUpdate();

  void SetLoadedVersions(absl::string_view model, int64_t versions);
  void CountLoad(absl::string_view model);
  void CountLoadFailure(absl::string_view model);

 private:
  static constexpr int kNumCodes = 17;
  struct PerRpc {
    prometheus::Histogram* latency = nullptr;
    std::array<std::atomic<prometheus::Counter*>, kNumCodes> by_code{};
  };
  struct PerModel {
    std::string label;
    std::array<PerRpc, kNumRpcs> rpcs;
    prometheus::Gauge* versions_loaded = nullptr;
    prometheus::Counter* loads = nullptr;
    prometheus::Counter* load_failures = nullptr;
  };
  PerModel& Model(absl::string_view model);
  PerModel* NewModel(const std::string& label);

  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>* requests_;
  prometheus::Family<prometheus::Histogram>* request_duration_;
  prometheus::Family<prometheus::Gauge>* versions_loaded_;
  prometheus::Family<prometheus::Counter>* loads_;
  prometheus::Family<prometheus::Counter>* load_failures_;
  std::array<prometheus::Histogram*, kNumRpcs> inference_duration_{};
  std::array<prometheus::Histogram*, kNumRpcs> batch_size_{};
  std::array<prometheus::Histogram*, kNumRpcs> batch_calls_{};
  prometheus::Histogram* queue_wait_;
  prometheus::Gauge* queue_depth_;
  prometheus::Gauge* streams_open_;
  prometheus::Family<prometheus::Counter>* streams_closed_;
  prometheus::Counter* stream_updates_;

  std::mutex mu_;  // guards models_ (the PerModel objects never move)
  absl::flat_hash_map<std::string, std::unique_ptr<PerModel>> models_;
  PerModel* unknown_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_METRICS_H_
