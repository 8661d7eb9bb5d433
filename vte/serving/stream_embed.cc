#include "vte/serving/stream_embed.h"

#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/serving/bundle_call.h"
#include "vte/serving/grpc_status.h"
#include "vte/serving/inference_tasks.h"
#include "vte/serving/ood_score.h"
#include "vte/serving/request_validation.h"
#include "vte/serving/server_config.h"
#include "vte/serving/vte_service_impl.h"
#include "vte/util/status_macros.h"

namespace vte::serving {

class StreamEmbedReactor final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  // Registered streams read; a refused one (`refusal` not OK) finishes at
  // once.
  StreamEmbedReactor(StreamRegistry* registry,
                     grpc::CallbackServerContext* context, std::string peer,
                     const absl::Status& refusal);

  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnDone() override;

  // From the reaper (registry lock held, so the stream is alive): closes a
  // stream that waited for its first message for longer than
  // `first_message_timeout`, or for any later one longer than
  // `idle_timeout`.
  void CloseIfIdle(absl::Time now, absl::Duration idle_timeout,
                   absl::Duration first_message_timeout);

  // From the inference pool.
  void RunUpdate();
  void DropUpdate(const absl::Status& status) {
    End(status,
        status.code() == absl::StatusCode::kCancelled ? "cancelled" : "error");
  }
  bool cancelled() const { return context_->IsCancelled(); }

 private:
  enum class Phase { kReading, kComputing, kWriting, kFinished };

  const VteServiceImpl& service() const { return *registry_->service_; }
  void Read();
  // Finishes the stream with `status` (once; later calls do nothing).
  void End(const absl::Status& status, const char* reason);
  // Handles one client message; returns the error that ends the stream.
  absl::Status Accept(const grpc::ByteBuffer& wire, bool* update_due);
  void SubmitUpdate();
  absl::Status ComputeUpdate(v1::StreamEmbedResponse* update);

  StreamRegistry* const registry_;
  grpc::CallbackServerContext* const context_;
  const std::string peer_;  // the client address the registry counts
  const absl::Time start_;
  const bool registered_;

  std::mutex mu_;
  Phase phase_ = Phase::kReading;  // guarded by mu_
  absl::Time last_heard_;          // guarded by mu_
  bool heard_first_ = false;       // guarded by mu_
  absl::Status status_;            // how it finished; guarded by mu_
  const char* reason_ = "completed";

  // Touched only by the one reaction or task in progress (the phases
  // hand over in sequence).
  grpc::ByteBuffer read_buffer_, write_buffer_;
  bool half_closed_ = false;
  ServableRef servable_;
  std::string model_;
  int64_t update_every_ = 0;
  bool with_ood_ = false;
  std::vector<float> obs_, act_;
  int64_t steps_ = 0, next_update_ = 0;
  int64_t cached_encoded_steps_ = -1;  // what `cached_` was computed from
  v1::StreamEmbedResponse cached_;
};

namespace {

class StreamUpdateTask final : public InferencePool::Task {
 public:
  explicit StreamUpdateTask(StreamEmbedReactor* stream) : stream_(stream) {}
  bool cancelled() const override { return stream_->cancelled(); }
  void Run(absl::Span<InferencePool::Task* const>) override {
    stream_->RunUpdate();
  }
  void Drop(const absl::Status& status) override {
    stream_->DropUpdate(status);
  }

 private:
  StreamEmbedReactor* stream_;
};

// The client address of a gRPC peer ("ipv4:10.0.0.7:51234" ->
// "ipv4:10.0.0.7", "ipv6:[::1]:5000" -> "ipv6:[::1]"); other peers (a unix
// socket) as they are.
std::string PeerAddress(const std::string& peer) {
  if (!absl::StartsWith(peer, "ipv4:") && !absl::StartsWith(peer, "ipv6:"))
    return peer;
  const size_t colon = peer.rfind(':');
  return colon > 4 ? peer.substr(0, colon) : peer;
}

}  // namespace

StreamEmbedReactor::StreamEmbedReactor(StreamRegistry* registry,
                                       grpc::CallbackServerContext* context,
                                       std::string peer,
                                       const absl::Status& refusal)
    : registry_(registry),
      context_(context),
      peer_(std::move(peer)),
      start_(absl::Now()),
      registered_(refusal.ok()),
      last_heard_(start_) {
  if (!refusal.ok()) {
    End(refusal, "refused");
    return;
  }
  Read();
}

void StreamEmbedReactor::Read() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (phase_ == Phase::kFinished) return;
    phase_ = Phase::kReading;
    last_heard_ = absl::Now();
  }
  StartRead(&read_buffer_);
}

void StreamEmbedReactor::End(const absl::Status& status, const char* reason) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (phase_ == Phase::kFinished) return;
    phase_ = Phase::kFinished;
    status_ = status;
    reason_ = reason;
  }
  if (registered_) registry_->Release(peer_);
  Finish(ToGrpcStatus(status));
}

void StreamEmbedReactor::CloseIfIdle(absl::Time now,
                                     absl::Duration idle_timeout,
                                     absl::Duration first_message_timeout) {
  bool first_due;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (phase_ != Phase::kReading) return;
    first_due = !heard_first_ && first_message_timeout < idle_timeout;
    const absl::Duration limit =
        first_due ? first_message_timeout : idle_timeout;
    if (now - last_heard_ <= limit) return;
  }
  if (first_due) {
    return End(absl::DeadlineExceededError(absl::StrFormat(
                   "stream silent: no first message (model_spec and "
                   "update_every) within %g s of opening "
                   "(streaming.first_message_timeout_seconds)",
                   absl::ToDoubleSeconds(first_message_timeout))),
               "first_message_timeout");
  }
  End(absl::DeadlineExceededError(absl::StrFormat(
          "stream idle: no message from the client for more than %g s "
          "(streaming.idle_timeout_seconds)",
          absl::ToDoubleSeconds(idle_timeout))),
      "idle_timeout");
}

void StreamEmbedReactor::OnReadDone(bool ok) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (phase_ == Phase::kFinished) return;  // closed while reading
    heard_first_ = true;
  }
  if (!ok) {
    if (context_->IsCancelled()) {
      return End(absl::CancelledError("the client cancelled the stream"),
                 "cancelled");
    }
    // the client half-closed: the whole trajectory, then OK
    half_closed_ = true;
    if (steps_ == 0) return End(absl::OkStatus(), "completed");
    return SubmitUpdate();
  }
  bool update_due = false;
  if (absl::Status s = Accept(read_buffer_, &update_due); !s.ok()) {
    return End(s, "error");
  }
  if (update_due) return SubmitUpdate();
  Read();
}

absl::Status StreamEmbedReactor::Accept(const grpc::ByteBuffer& wire,
                                        bool* update_due) {
  v1::StreamEmbedRequest m;
  grpc::ByteBuffer payload(wire);
  if (!grpc::SerializationTraits<google::protobuf::Message>::Deserialize(
           &payload, &m)
           .ok()) {
    return absl::InvalidArgumentError(
        "request: the payload is not a valid vte.v1.StreamEmbedRequest "
        "(malformed protobuf, or a string field that is not UTF-8)");
  }
  if (service().draining()) {
    return absl::UnavailableError(
        "the server is draining (shutting down); retry elsewhere");
  }
  const v1::ServerLimits& limits = service().config().limits();
  if (servable_.bundle == nullptr) {  // the first message
    model_ = m.model_spec().name();
    if (auto s = ValidateStreamStart(m, limits); !s.ok()) return s;
    auto found = service().repository().Get(m.model_spec().name(),
                                            m.model_spec().version());
    if (!found.ok()) return found.status();
    servable_ = *std::move(found);
    update_every_ = m.update_every();
    next_update_ = update_every_;
    with_ood_ = m.with_ood_score();
    const v1::ModelManifest& manifest = servable_.bundle->manifest();
    if (with_ood_ && !manifest.has_ood()) {
      return absl::FailedPreconditionError(absl::StrCat(
          "with_ood_score: ", manifest.name(), " version ", servable_.version,
          " has no out-of-distribution calibration (manifest.ood)"));
    }
    // a stream carries no rewards, and a GCPC goal token is the return
    if (manifest.encoder() == v1::ModelManifest::GCPC) {
      return absl::FailedPreconditionError(absl::StrCat(
          "model_spec: ", manifest.name(), " version ", servable_.version,
          " is a GCPC model, which needs each step's reward; StreamEmbed "
          "carries none (use Embed with trajectory.rewards)"));
    }
  }
  const v1::ModelManifest& manifest = servable_.bundle->manifest();
  if (auto s = ValidateStreamSteps(m, manifest, limits, steps_); !s.ok())
    return s;
  obs_.insert(obs_.end(), m.observations().begin(), m.observations().end());
  act_.insert(act_.end(), m.actions().begin(), m.actions().end());
  steps_ += m.steps();
  if (steps_ >= next_update_) {
    next_update_ = (steps_ / update_every_ + 1) * update_every_;
    *update_due = true;
  }
  return absl::OkStatus();
}

void StreamEmbedReactor::SubmitUpdate() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (phase_ == Phase::kFinished) return;
    phase_ = Phase::kComputing;
  }
  // a refused task is dropped (DropUpdate) on this thread
  service()
      .pool()
      .Submit(std::make_unique<StreamUpdateTask>(this))
      .IgnoreError();
}

absl::Status StreamEmbedReactor::ComputeUpdate(v1::StreamEmbedResponse* u) {
  const Bundle& bundle = *servable_.bundle;
  const v1::ModelManifest& manifest = bundle.manifest();
  const int64_t encoded = bundle.EncodedSteps(steps_);
  if (encoded != cached_encoded_steps_) {
    const absl::Time start = absl::Now();
    // no rewards: a stream of a GCPC model is refused at its start
    const TrajectoryInput traj{obs_, act_, steps_, {}};
    std::vector<float> mu, logvar, probabilities, returns, scores;
    const int dim = manifest.embedding_dim();
    const int levels = manifest.level_names_size();
    absl::Status s = CallBundle("Embed", [&] {
      VTE_RETURN_IF_ERROR(bundle.Embed({traj}, &mu, &logvar));
      VTE_RETURN_IF_ERROR(CheckAnswerSize("Embed", mu.size(), dim));
      VTE_RETURN_IF_ERROR(CheckAnswerSize("Embed", logvar.size(), dim));
      VTE_RETURN_IF_ERROR(bundle.Classify(mu, &probabilities));
      VTE_RETURN_IF_ERROR(bundle.PredictReturn(mu, &returns));
      constexpr absl::string_view kHeads = "Classify / PredictReturn";
      VTE_RETURN_IF_ERROR(
          CheckAnswerSize(kHeads, probabilities.size(), levels));
      VTE_RETURN_IF_ERROR(CheckAnswerSize(kHeads, returns.size(), 1));
      if (with_ood_) {
        VTE_RETURN_IF_ERROR(ComputeOodScores(bundle, {traj}, mu, logvar,
                                             manifest.ood().score(),
                                             manifest.ood(), &scores));
      }
      return absl::OkStatus();
    });
    if (!s.ok()) return s;
    if (ServingMetrics* m = service().metrics())
      m->RecordInference(Rpc::kStreamEmbed, 1, 1, absl::Now() - start);
    cached_.Clear();
    v1::Embedding* e = cached_.mutable_embedding();
    e->mutable_mean()->Assign(mu.begin(), mu.end());
    e->mutable_log_variance()->Assign(logvar.begin(), logvar.end());
    if (with_ood_)
      *e->mutable_ood() = DescribeOodScore(scores[0], manifest.ood());
    DescribeClassification(probabilities, manifest,
                           cached_.mutable_classification());
    cached_.set_predicted_return(returns[0]);
    cached_encoded_steps_ = encoded;
  }
  *u = cached_;
  u->mutable_model_spec()->set_name(model_);
  u->mutable_model_spec()->set_version(servable_.version);
  u->set_steps(steps_);
  u->set_final(half_closed_);
  return absl::OkStatus();
}

void StreamEmbedReactor::RunUpdate() {
  v1::StreamEmbedResponse update;
  if (absl::Status s = ComputeUpdate(&update); !s.ok()) return End(s, "error");
  bool own = false;
  write_buffer_.Clear();
  if (!grpc::SerializationTraits<google::protobuf::Message>::Serialize(
           update, &write_buffer_, &own)
           .ok()) {
    return End(absl::InternalError("response: cannot serialise"), "error");
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (phase_ == Phase::kFinished) return;
    phase_ = Phase::kWriting;
  }
  if (ServingMetrics* m = service().metrics()) m->CountStreamUpdate();
  StartWrite(&write_buffer_);
}

void StreamEmbedReactor::OnWriteDone(bool ok) {
  if (!ok) {
    return End(absl::CancelledError("the client went away"), "cancelled");
  }
  if (half_closed_) return End(absl::OkStatus(), "completed");
  Read();
}

void StreamEmbedReactor::OnDone() {
  if (registered_) registry_->Remove(this);
  absl::Status status;
  const char* reason;
  {
    std::lock_guard<std::mutex> lock(mu_);
    status = status_;
    reason = reason_;
  }
  if (ServingMetrics* m = service().metrics()) {
    m->RecordRequest(Rpc::kStreamEmbed, model_, status.code(),
                     absl::Now() - start_);
    m->CountStreamClosed(reason);
  }
  if (!status.ok() && status.code() != absl::StatusCode::kCancelled) {
    service().LogFailure(Rpc::kStreamEmbed, model_, status, context_->peer());
  }
  delete this;
}

StreamRegistry::StreamRegistry(const VteServiceImpl* service)
    : service_(service),
      idle_timeout_(StreamIdleTimeout(service->config())),
      first_message_timeout_(StreamFirstMessageTimeout(service->config())),
      reaper_([this] { ReaperMain(); }) {}

StreamRegistry::~StreamRegistry() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  reaper_.join();
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
StreamRegistry::Open(grpc::CallbackServerContext* context) {
  absl::Status refusal;
  const v1::StreamingConfig& config = service_->config().streaming();
  std::string peer = PeerAddress(context->peer());
  std::unique_lock<std::mutex> lock(mu_);
  std::lock_guard<std::mutex> peers_lock(peers_mu_);
  int& from_peer = per_peer_[peer];
  if (admitted_.load() >= config.max_streams()) {
    refusal = absl::ResourceExhaustedError(absl::StrCat(
        "streams: ", config.max_streams(),
        " streams are open, the server limit max_streams; retry later"));
  } else if (from_peer >= config.max_streams_per_peer()) {
    refusal = absl::ResourceExhaustedError(absl::StrCat(
        "streams: ", from_peer, " streams are open from ", peer,
        ", the server limit streaming.max_streams_per_peer; close one or "
        "retry later"));
  } else if (service_->draining()) {
    refusal = absl::UnavailableError(
        "the server is draining (shutting down); retry elsewhere");
  }
  if (refusal.ok()) {
    ++from_peer;
  } else if (from_peer == 0) {
    per_peer_.erase(peer);
  }
  // (registered before it can finish, so that Remove always finds it)
  auto* stream = new StreamEmbedReactor(this, context, peer, refusal);
  if (refusal.ok()) {
    streams_.insert(stream);
    const int64_t open = ++admitted_;
    if (ServingMetrics* m = service_->metrics()) m->SetOpenStreams(open);
  }
  return stream;
}

void StreamRegistry::Release(const std::string& peer) {
  // (no mu_: the reaper holds it when it closes an idle stream)
  {
    std::lock_guard<std::mutex> lock(peers_mu_);
    auto it = per_peer_.find(peer);
    if (it != per_peer_.end() && --it->second <= 0) per_peer_.erase(it);
  }
  const int64_t open = --admitted_;
  if (ServingMetrics* m = service_->metrics()) m->SetOpenStreams(open);
}

void StreamRegistry::Remove(StreamEmbedReactor* stream) {
  std::lock_guard<std::mutex> lock(mu_);
  streams_.erase(stream);
}

int64_t StreamRegistry::open_streams() const { return admitted_.load(); }

void StreamRegistry::ReaperMain() {
  // a quarter of the timeout between checks: a stream is closed within
  // 1.25 timeouts of its client's last message
  const absl::Duration period =
      std::clamp(std::min(idle_timeout_, first_message_timeout_) / 4,
                 absl::Milliseconds(10), absl::Seconds(1));
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    wake_.wait_for(lock, absl::ToChronoNanoseconds(period));
    if (stopping_) break;
    const absl::Time now = absl::Now();
    for (StreamEmbedReactor* s : streams_)
      s->CloseIfIdle(now, idle_timeout_, first_message_timeout_);
  }
}

}  // namespace vte::serving
