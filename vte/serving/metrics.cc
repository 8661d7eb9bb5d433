#include "vte/serving/metrics.h"

#include <utility>

namespace vte::serving {
namespace {

// 50 us .. 10 s: Act answers in well under a millisecond, a large Embed call
// in seconds.
prometheus::Histogram::BucketBoundaries LatencyBuckets() {
  return {5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2,
          5e-2, 0.1,  0.25,   0.5,  1.0,  2.5,    5.0,  10.0};
}

prometheus::Histogram::BucketBoundaries PowersOfTwo(double max) {
  prometheus::Histogram::BucketBoundaries b;
  for (double x = 1; x <= max; x *= 2) b.push_back(x);
  return b;
}

constexpr const char* kUnknownModel = "_unknown";
// The label of calls that name no model (ListModels, ReloadModels).
constexpr const char* kNoModel = "_none";

}  // namespace

absl::string_view StatusCodeName(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kOk:
      return "OK";
    case absl::StatusCode::kCancelled:
      return "CANCELLED";
    case absl::StatusCode::kUnknown:
      return "UNKNOWN";
    case absl::StatusCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case absl::StatusCode::kDeadlineExceeded:
      return "DEADLINE_EXCEEDED";
    case absl::StatusCode::kNotFound:
      return "NOT_FOUND";
    case absl::StatusCode::kAlreadyExists:
      return "ALREADY_EXISTS";
    case absl::StatusCode::kPermissionDenied:
      return "PERMISSION_DENIED";
    case absl::StatusCode::kResourceExhausted:
      return "RESOURCE_EXHAUSTED";
    case absl::StatusCode::kFailedPrecondition:
      return "FAILED_PRECONDITION";
    case absl::StatusCode::kAborted:
      return "ABORTED";
    case absl::StatusCode::kOutOfRange:
      return "OUT_OF_RANGE";
    case absl::StatusCode::kUnimplemented:
      return "UNIMPLEMENTED";
    case absl::StatusCode::kInternal:
      return "INTERNAL";
    case absl::StatusCode::kUnavailable:
      return "UNAVAILABLE";
    case absl::StatusCode::kDataLoss:
      return "DATA_LOSS";
    case absl::StatusCode::kUnauthenticated:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

ServingMetrics::ServingMetrics()
    : registry_(std::make_shared<prometheus::Registry>()) {
  requests_ = &prometheus::BuildCounter()
                   .Name("vte_requests_total")
                   .Help("Finished requests by method, model and status code.")
                   .Register(*registry_);
  request_duration_ = &prometheus::BuildHistogram()
                           .Name("vte_request_duration_seconds")
                           .Help("Time from a request's arrival to its reply.")
                           .Register(*registry_);
  auto& inference = prometheus::BuildHistogram()
                        .Name("vte_inference_duration_seconds")
                        .Help("Time of one forward pass (possibly batched).")
                        .Register(*registry_);
  auto& batch_size =
      prometheus::BuildHistogram()
          .Name("vte_batch_size")
          .Help("Rows (states or trajectories) per forward pass.")
          .Register(*registry_);
  auto& batch_calls = prometheus::BuildHistogram()
                          .Name("vte_batch_calls")
                          .Help("Calls merged into one forward pass.")
                          .Register(*registry_);
  // only the inference RPCs run forward passes
  for (int i = 0; i < kNumRpcs; ++i) {
    const Rpc rpc = static_cast<Rpc>(i);
    if (rpc == Rpc::kListModels || rpc == Rpc::kGetModelMetadata ||
        rpc == Rpc::kReloadModels) {
      continue;
    }
    std::string method(RpcName(rpc));
    inference_duration_[i] =
        &inference.Add({{"method", method}}, LatencyBuckets());
    batch_size_[i] = &batch_size.Add({{"method", method}}, PowersOfTwo(4096));
    batch_calls_[i] = &batch_calls.Add({{"method", method}}, PowersOfTwo(256));
  }
  queue_wait_ = &prometheus::BuildHistogram()
                     .Name("vte_queue_wait_seconds")
                     .Help("Time a call waited for an inference worker.")
                     .Register(*registry_)
                     .Add({}, LatencyBuckets());
  queue_depth_ = &prometheus::BuildGauge()
                      .Name("vte_queue_depth")
                      .Help("Calls waiting for an inference worker.")
                      .Register(*registry_)
                      .Add({});
  streams_open_ = &prometheus::BuildGauge()
                       .Name("vte_streams_open")
                       .Help("StreamEmbed streams holding state.")
                       .Register(*registry_)
                       .Add({});
  streams_closed_ = &prometheus::BuildCounter()
                         .Name("vte_streams_closed_total")
                         .Help("StreamEmbed streams ended, by reason.")
                         .Register(*registry_);
  for (const char* reason : {"completed", "cancelled", "idle_timeout",
                             "first_message_timeout", "refused", "error"}) {
    streams_closed_->Add({{"reason", reason}});
  }
  stream_updates_ = &prometheus::BuildCounter()
                         .Name("vte_stream_updates_total")
                         .Help("StreamEmbed updates sent.")
                         .Register(*registry_)
                         .Add({});
  versions_loaded_ = &prometheus::BuildGauge()
                          .Name("vte_model_versions_loaded")
                          .Help("Versions of a model currently serving.")
                          .Register(*registry_);
  loads_ = &prometheus::BuildCounter()
                .Name("vte_model_loads_total")
                .Help("Model versions loaded, validated and swapped in.")
                .Register(*registry_);
  load_failures_ = &prometheus::BuildCounter()
                        .Name("vte_model_load_failures_total")
                        .Help(
                            "Model versions refused at load (the previous "
                            "version kept serving).")
                        .Register(*registry_);
  auto unknown = std::make_unique<PerModel>();
  unknown->label = kUnknownModel;
  unknown_ = unknown.get();
  for (int i = 0; i < kNumRpcs; ++i) {
    unknown_->rpcs[i].latency = &request_duration_->Add(
        {{"method", std::string(RpcName(static_cast<Rpc>(i)))},
         {"model", kUnknownModel}},
        LatencyBuckets());
  }
  models_.emplace(kUnknownModel, std::move(unknown));
  NewModel(kNoModel);
}

ServingMetrics::PerModel* ServingMetrics::NewModel(const std::string& label) {
  auto m = std::make_unique<PerModel>();
  m->label = label;
  for (int i = 0; i < kNumRpcs; ++i) {
    m->rpcs[i].latency = &request_duration_->Add(
        {{"method", std::string(RpcName(static_cast<Rpc>(i)))},
         {"model", label}},
        LatencyBuckets());
  }
  m->versions_loaded = &versions_loaded_->Add({{"model", label}});
  m->loads = &loads_->Add({{"model", label}});
  m->load_failures = &load_failures_->Add({{"model", label}});
  PerModel* raw = m.get();
  models_.emplace(label, std::move(m));
  return raw;
}

void ServingMetrics::AddModel(absl::string_view model) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!models_.contains(model)) NewModel(std::string(model));
}

ServingMetrics::PerModel& ServingMetrics::Model(absl::string_view model) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = models_.find(model.empty() ? absl::string_view(kNoModel) : model);
  return it == models_.end() ? *unknown_ : *it->second;
}

void ServingMetrics::RecordRequest(Rpc rpc, absl::string_view model,
                                   absl::StatusCode code,
                                   absl::Duration latency) {
  PerModel& m = Model(model);
  PerRpc& r = m.rpcs[static_cast<int>(rpc)];
  int c = static_cast<int>(code);
  if (c < 0 || c >= kNumCodes) c = static_cast<int>(absl::StatusCode::kUnknown);
  prometheus::Counter* counter = r.by_code[c].load(std::memory_order_acquire);
  if (counter == nullptr) {
    // Family::Add returns the existing counter for equal labels, so racing
    // threads end up with the same one
    counter = &requests_->Add(
        {{"method", std::string(RpcName(rpc))},
         {"model", m.label},
         {"code",
          std::string(StatusCodeName(static_cast<absl::StatusCode>(c)))}});
    r.by_code[c].store(counter, std::memory_order_release);
  }
  counter->Increment();
  r.latency->Observe(absl::ToDoubleSeconds(latency));
}

void ServingMetrics::RecordInference(Rpc rpc, int64_t rows, int64_t calls,
                                     absl::Duration compute) {
  int i = static_cast<int>(rpc);
  if (inference_duration_[i] == nullptr) return;
  inference_duration_[i]->Observe(absl::ToDoubleSeconds(compute));
  batch_size_[i]->Observe(static_cast<double>(rows));
  batch_calls_[i]->Observe(static_cast<double>(calls));
}

void ServingMetrics::RecordQueueWait(absl::Duration wait) {
  queue_wait_->Observe(absl::ToDoubleSeconds(wait));
}

void ServingMetrics::SetQueueDepth(int64_t depth) {
  queue_depth_->Set(static_cast<double>(depth));
}

void ServingMetrics::SetOpenStreams(int64_t streams) {
  streams_open_->Set(static_cast<double>(streams));
}

void ServingMetrics::CountStreamClosed(absl::string_view reason) {
  streams_closed_->Add({{"reason", std::string(reason)}}).Increment();
}

void ServingMetrics::CountStreamUpdate() { stream_updates_->Increment(); }

void ServingMetrics::SetLoadedVersions(absl::string_view model,
                                       int64_t versions) {
  AddModel(model);
  if (auto* g = Model(model).versions_loaded)
    g->Set(static_cast<double>(versions));
}

void ServingMetrics::CountLoad(absl::string_view model) {
  AddModel(model);
  if (auto* c = Model(model).loads) c->Increment();
}

void ServingMetrics::CountLoadFailure(absl::string_view model) {
  AddModel(model);
  if (auto* c = Model(model).load_failures) c->Increment();
}

}  // namespace vte::serving
