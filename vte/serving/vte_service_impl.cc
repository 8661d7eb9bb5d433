#include "vte/serving/vte_service_impl.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <exception>
#include <type_traits>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "vte/search/search_index.h"
#include "vte/serving/grpc_status.h"
#include "vte/serving/ood_score.h"
#include "vte/serving/request_validation.h"
#include "vte/serving/stream_embed.h"
#include "vte/util/status_macros.h"

namespace vte::serving {
namespace {

// Batch kinds (InferencePool::BatchKey::kind).
constexpr int kEmbedKind = 1;
constexpr int kActDeterministicKind = 2;

// A bundle method call; an exception escaping a bundle is a server bug.
template <typename F>
absl::Status CallBundle(absl::string_view method, F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat(method, ": ", e.what()));
  }
}

void FillSpec(const std::string& name, int64_t version, v1::ModelSpec* spec) {
  spec->set_name(name);
  spec->set_version(version);
}

template <typename T>
void CopyInto(const float* src, int64_t n,
              google::protobuf::RepeatedField<T>* dst) {
  dst->Resize(static_cast<int>(n), T());
  std::copy(src, src + n, dst->mutable_data());
}

// A call whose work runs on the inference pool.
class PoolTask : public InferencePool::Task {
 public:
  PoolTask(std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable)
      : call_(std::move(call)), servable_(std::move(servable)) {}

  absl::Time deadline() const override {
    auto d = call_->context()->deadline();
    if (d == std::chrono::system_clock::time_point::max())
      return absl::InfiniteFuture();
    return absl::FromChrono(d);
  }
  bool cancelled() const override { return call_->context()->IsCancelled(); }
  void Drop(const absl::Status& status) override { call_->Finish(status); }

 protected:
  const Bundle& bundle() const { return *servable_.bundle; }
  const v1::ServerLimits& limits() const {
    return call_->service().config().limits();
  }
  void RecordInference(Rpc rpc, int64_t rows, int64_t calls,
                       absl::Time start) const {
    if (ServingMetrics* m = call_->service().metrics()) {
      m->RecordInference(rpc, rows, calls, absl::Now() - start);
    }
  }
  const v1::ModelManifest& manifest() const {
    return servable_.bundle->manifest();
  }
  int64_t version() const { return servable_.version; }
  void Finish(const absl::Status& status) { call_->Finish(status); }

  // The embeddings a Classify, PredictReturn or Search request names: its
  // trajectories' posterior means (computed into *mu) or its own
  // embeddings, validated; exactly one of the two inputs is non-null.
  absl::Status EmbeddingsOf(const v1::TrajectoryList* trajectories,
                            const v1::EmbeddingList* embeddings,
                            std::vector<float>* mu,
                            absl::Span<const float>* out, int64_t* rows) const {
    if (trajectories != nullptr) {
      std::vector<TrajectoryInput> views;
      std::vector<float> logvar;
      VTE_RETURN_IF_ERROR(
          ValidateTrajectories(trajectories->trajectories(), manifest(),
                               limits(), "trajectories.trajectories", &views));
      VTE_RETURN_IF_ERROR(CallBundle(
          "Embed", [&] { return bundle().Embed(views, mu, &logvar); }));
      if (static_cast<int64_t>(mu->size()) !=
          static_cast<int64_t>(views.size()) * manifest().embedding_dim()) {
        return absl::InternalError(
            "Embed: the model answered the wrong number of values");
      }
      *out = *mu;
      *rows = views.size();
      return absl::OkStatus();
    }
    VTE_RETURN_IF_ERROR(
        ValidateEmbeddings(*embeddings, manifest(), limits(), "embeddings"));
    *out = absl::Span<const float>(embeddings->values().data(),
                                   embeddings->values_size());
    *rows = embeddings->count();
    return absl::OkStatus();
  }

  std::unique_ptr<VteServiceImpl::Call> call_;
  ServableRef servable_;
};

class EmbedTask final : public PoolTask {
 public:
  EmbedTask(std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
            const v1::EmbedRequest* request, v1::EmbedResponse* response)
      : PoolTask(std::move(call), std::move(servable)),
        request_(request),
        response_(response) {}

  InferencePool::BatchKey batch_key() const override {
    return {servable_.bundle.get(), kEmbedKind};
  }
  int64_t batch_rows() const override { return request_->trajectories_size(); }

  void Run(absl::Span<InferencePool::Task* const> batch) override {
    // validate each call; run the valid ones as one forward pass
    std::vector<EmbedTask*> valid;
    std::vector<TrajectoryInput> all;
    for (InferencePool::Task* t : batch) {
      auto* task = static_cast<EmbedTask*>(t);
      absl::Status s =
          ValidateTrajectories(task->request_->trajectories(), manifest(),
                               limits(), "trajectories", &task->views_);
      if (s.ok() && task->request_->with_ood_score() && !manifest().has_ood()) {
        s = absl::FailedPreconditionError(absl::StrCat(
            "with_ood_score: ", manifest().name(), " version ", version(),
            " has no out-of-distribution calibration (manifest.ood)"));
      }
      if (!s.ok()) {
        task->Finish(s);
        continue;
      }
      valid.push_back(task);
      all.insert(all.end(), task->views_.begin(), task->views_.end());
    }
    if (valid.empty()) return;
    std::vector<float> mu, logvar;
    absl::Time start = absl::Now();
    absl::Status s =
        CallBundle("Embed", [&] { return bundle().Embed(all, &mu, &logvar); });
    RecordInference(Rpc::kEmbed, all.size(), valid.size(), start);
    const int64_t dim = manifest().embedding_dim();
    if (s.ok() && (static_cast<int64_t>(mu.size()) !=
                       static_cast<int64_t>(all.size()) * dim ||
                   logvar.size() != mu.size())) {
      s = absl::InternalError(
          "Embed: the model answered the wrong number of values");
    }
    int64_t row = 0;
    for (EmbedTask* task : valid) {
      if (!s.ok()) {
        task->Finish(s);
        continue;
      }
      v1::EmbedResponse* r = task->response_;
      const int64_t first = row, n = task->views_.size();
      std::vector<float> scores;
      if (task->request_->with_ood_score()) {
        const v1::OodCalibration& c = manifest().ood();
        absl::Status ood = CallBundle("OodScores", [&] {
          return ComputeOodScores(
              bundle(), task->views_,
              absl::MakeConstSpan(mu).subspan(first * dim, n * dim),
              absl::MakeConstSpan(logvar).subspan(first * dim, n * dim),
              c.score(), c, &scores);
        });
        if (ood.ok() && static_cast<int64_t>(scores.size()) != n) {
          ood = absl::InternalError("OodScores: wrong number of scores");
        }
        if (!ood.ok()) {
          row += n;
          task->Finish(ood);
          continue;
        }
      }
      FillSpec(task->request_->model_spec().name(), version(),
               r->mutable_model_spec());
      r->set_embedding_dim(dim);
      r->mutable_embeddings()->Reserve(task->views_.size());
      for (int64_t i = 0; i < n; ++i, ++row) {
        v1::Embedding* e = r->add_embeddings();
        CopyInto(mu.data() + row * dim, dim, e->mutable_mean());
        CopyInto(logvar.data() + row * dim, dim, e->mutable_log_variance());
        if (!scores.empty()) {
          *e->mutable_ood() = DescribeOodScore(scores[i], manifest().ood());
        }
      }
      task->Finish(absl::OkStatus());
    }
  }

 private:
  const v1::EmbedRequest* request_;
  v1::EmbedResponse* response_;
  std::vector<TrajectoryInput> views_;
};

// Classify and PredictReturn: from trajectories (embedded first) or
// embeddings. Not batched.
template <typename Request, typename Response>
class HeadTask final : public PoolTask {
 public:
  HeadTask(std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
           const Request* request, Response* response)
      : PoolTask(std::move(call), std::move(servable)),
        request_(request),
        response_(response) {}

  void Run(absl::Span<InferencePool::Task* const>) override {
    const Rpc rpc = call_->rpc();
    absl::Span<const float> embeddings;
    std::vector<float> mu;
    int64_t rows = 0;
    absl::Time start = absl::Now();
    const v1::TrajectoryList* trajectory_input = nullptr;
    const v1::EmbeddingList* embedding_input = nullptr;
    switch (request_->input_case()) {
      case Request::kTrajectories:
        trajectory_input = &request_->trajectories();
        break;
      case Request::kEmbeddings:
        embedding_input = &request_->embeddings();
        break;
      default:
        return Finish(absl::InvalidArgumentError(
            "input: set one of trajectories or embeddings"));
    }
    if (auto s = EmbeddingsOf(trajectory_input, embedding_input, &mu,
                              &embeddings, &rows);
        !s.ok())
      return Finish(s);
    FillSpec(request_->model_spec().name(), version(),
             response_->mutable_model_spec());
    std::vector<float> out;
    if constexpr (std::is_same_v<Response, v1::ClassifyResponse>) {
      absl::Status s = CallBundle(
          "Classify", [&] { return bundle().Classify(embeddings, &out); });
      RecordInference(rpc, rows, 1, start);
      const int levels = manifest().level_names_size();
      if (s.ok() && static_cast<int64_t>(out.size()) != rows * levels) {
        s = absl::InternalError(
            "Classify: the model answered the wrong number of values");
      }
      if (!s.ok()) return Finish(s);
      *response_->mutable_level_names() = manifest().level_names();
      response_->mutable_classifications()->Reserve(rows);
      for (int64_t i = 0; i < rows; ++i) {
        const float* p = out.data() + i * levels;
        int best = static_cast<int>(std::max_element(p, p + levels) - p);
        v1::Classification* c = response_->add_classifications();
        c->set_level(best);
        c->set_level_name(manifest().level_names(best));
        CopyInto(p, levels, c->mutable_probabilities());
      }
    } else {
      absl::Status s = CallBundle("PredictReturn", [&] {
        return bundle().PredictReturn(embeddings, &out);
      });
      RecordInference(rpc, rows, 1, start);
      if (s.ok() && static_cast<int64_t>(out.size()) != rows) {
        s = absl::InternalError(
            "PredictReturn: the model answered the wrong number of values");
      }
      if (!s.ok()) return Finish(s);
      CopyInto(out.data(), rows, response_->mutable_returns());
    }
    Finish(absl::OkStatus());
  }

 private:
  const Request* request_;
  Response* response_;
};

class ActTask final : public PoolTask {
 public:
  ActTask(std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
          const v1::ActRequest* request, v1::ActResponse* response)
      : PoolTask(std::move(call), std::move(servable)),
        request_(request),
        response_(response) {}

  // sampled calls keep their own seed, so only deterministic ones merge
  InferencePool::BatchKey batch_key() const override {
    if (request_->sample()) return {};
    return {servable_.bundle.get(), kActDeterministicKind};
  }
  int64_t batch_rows() const override {
    return std::max(1, request_->num_states());
  }

  void Run(absl::Span<InferencePool::Task* const> batch) override {
    std::vector<ActTask*> valid;
    int64_t rows = 0;
    bool contiguous = batch.size() == 1;
    for (InferencePool::Task* t : batch) {
      auto* task = static_cast<ActTask*>(t);
      absl::Status s = ValidateActRequest(*task->request_, manifest(), limits(),
                                          &task->broadcast_);
      if (!s.ok()) {
        task->Finish(s);
        continue;
      }
      contiguous &= !task->broadcast_;
      valid.push_back(task);
      rows += task->request_->num_states();
    }
    if (valid.empty()) return;

    // inputs: the request's own arrays when possible, else gathered
    const int64_t obs_dim = manifest().obs_dim(),
                  dim = manifest().embedding_dim();
    const int64_t act_dim = manifest().act_dim();
    thread_local std::vector<float> states, embeddings, actions;
    absl::Span<const float> states_in, embeddings_in;
    if (contiguous) {
      const v1::ActRequest& r = *valid.front()->request_;
      states_in = absl::Span<const float>(r.states().data(), r.states_size());
      embeddings_in =
          absl::Span<const float>(r.embeddings().data(), r.embeddings_size());
    } else {
      states.clear();
      embeddings.clear();
      states.reserve(rows * obs_dim);
      embeddings.reserve(rows * dim);
      for (ActTask* task : valid) {
        const v1::ActRequest& r = *task->request_;
        states.insert(states.end(), r.states().begin(), r.states().end());
        if (task->broadcast_) {
          for (int i = 0; i < r.num_states(); ++i) {
            embeddings.insert(embeddings.end(), r.embeddings().begin(),
                              r.embeddings().end());
          }
        } else {
          embeddings.insert(embeddings.end(), r.embeddings().begin(),
                            r.embeddings().end());
        }
      }
      states_in = states;
      embeddings_in = embeddings;
    }
    const v1::ActRequest& first = *valid.front()->request_;
    absl::Time start = absl::Now();
    absl::Status s = CallBundle("Act", [&] {
      return bundle().Act(states_in, embeddings_in, !first.sample(),
                          first.seed(), &actions);
    });
    RecordInference(Rpc::kAct, rows, valid.size(), start);
    if (s.ok() && static_cast<int64_t>(actions.size()) != rows * act_dim) {
      s = absl::InternalError(
          "Act: the model answered the wrong number of values");
    }
    int64_t row = 0;
    for (ActTask* task : valid) {
      if (!s.ok()) {
        task->Finish(s);
        continue;
      }
      v1::ActResponse* r = task->response_;
      FillSpec(task->request_->model_spec().name(), version(),
               r->mutable_model_spec());
      r->set_act_dim(act_dim);
      const int64_t n = task->request_->num_states();
      CopyInto(actions.data() + row * act_dim, n * act_dim,
               r->mutable_actions());
      row += n;
      task->Finish(absl::OkStatus());
    }
  }

 private:
  const v1::ActRequest* request_;
  v1::ActResponse* response_;
  bool broadcast_ = false;
};

// Search: embeds trajectory queries first, then looks the queries up in
// the bundle's index. Not batched.
class SearchTask final : public PoolTask {
 public:
  SearchTask(std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
             const v1::SearchRequest* request, v1::SearchResponse* response)
      : PoolTask(std::move(call), std::move(servable)),
        request_(request),
        response_(response) {}

  void Run(absl::Span<InferencePool::Task* const>) override {
    if (auto s = ValidateSearchK(request_->k(), limits()); !s.ok())
      return Finish(s);
    const SearchIndex* index = bundle().search_index();
    if (index == nullptr) {
      return Finish(absl::FailedPreconditionError(absl::StrCat(
          manifest().name(), " version ", version(),
          " has no search index (build one with vte-trainer index)")));
    }
    absl::Span<const float> queries;
    std::vector<float> mu;
    absl::Time start = absl::Now();
    int64_t rows = 0;
    const v1::TrajectoryList* trajectory_input = nullptr;
    const v1::EmbeddingList* embedding_input = nullptr;
    switch (request_->query_case()) {
      case v1::SearchRequest::kTrajectories:
        trajectory_input = &request_->trajectories();
        break;
      case v1::SearchRequest::kEmbeddings:
        embedding_input = &request_->embeddings();
        break;
      default:
        return Finish(absl::InvalidArgumentError(
            "query: set one of trajectories or embeddings"));
    }
    if (auto s = EmbeddingsOf(trajectory_input, embedding_input, &mu, &queries,
                              &rows);
        !s.ok())
      return Finish(s);
    const auto found = index->Search(queries, request_->k());
    RecordInference(Rpc::kSearch, rows, 1, start);
    FillSpec(request_->model_spec().name(), version(),
             response_->mutable_model_spec());
    response_->set_index_kind(index->kind());
    response_->set_index_size(index->size());
    const auto& levels = manifest().level_names();
    for (const auto& hits : found) {
      v1::SearchResult* result = response_->add_results();
      for (const SearchIndex::Hit& h : hits) {
        v1::Neighbor* n = result->add_neighbors();
        n->set_trajectory_id(h.entry->id);
        n->set_distance(h.distance);
        n->set_level(h.entry->level);
        if (h.entry->level >= 0 && h.entry->level < levels.size())
          n->set_level_name(levels[h.entry->level]);
        n->set_episode_return(h.entry->episode_return);
        n->set_split(h.entry->split);
      }
    }
    Finish(absl::OkStatus());
  }

 private:
  const v1::SearchRequest* request_;
  v1::SearchResponse* response_;
};

// Call::Adopt with the method's message types.
template <typename Request, typename Response>
bool Parse(VteServiceImpl::Call& call, const grpc::ByteBuffer* wire_request,
           grpc::ByteBuffer* wire_response, const Request** request,
           Response** response) {
  auto q = std::make_unique<Request>();
  auto r = std::make_unique<Response>();
  *request = q.get();
  *response = r.get();
  return call.Adopt(*wire_request, wire_response, std::move(q), std::move(r));
}

v1::ReloadModelsResponse::Change::Kind ToProto(
    ModelRepository::Change::Kind kind) {
  switch (kind) {
    case ModelRepository::Change::Kind::kLoaded:
      return v1::ReloadModelsResponse::Change::LOADED;
    case ModelRepository::Change::Kind::kUnloaded:
      return v1::ReloadModelsResponse::Change::UNLOADED;
    case ModelRepository::Change::Kind::kFailed:
      return v1::ReloadModelsResponse::Change::FAILED;
  }
  return v1::ReloadModelsResponse::Change::KIND_UNSPECIFIED;
}

}  // namespace

VteServiceImpl::Call::Call(const VteServiceImpl* service, Rpc rpc,
                           grpc::CallbackServerContext* context)
    : service_(service),
      rpc_(rpc),
      context_(context),
      reactor_(context->DefaultReactor()),
      start_(absl::Now()) {
  std::lock_guard<std::mutex> lock(service_->in_flight_mu_);
  ++service_->in_flight_;
}

bool VteServiceImpl::Call::Adopt(
    const grpc::ByteBuffer& wire_request, grpc::ByteBuffer* wire_response,
    std::unique_ptr<google::protobuf::Message> request,
    std::unique_ptr<google::protobuf::Message> response) {
  request_ = std::move(request);
  response_ = std::move(response);
  // (no buffer at all is an empty message)
  if (wire_request.Valid()) {
    grpc::ByteBuffer payload(wire_request);  // shares the slices
    if (!grpc::SerializationTraits<google::protobuf::Message>::Deserialize(
             &payload, request_.get())
             .ok()) {
      response_.reset();
      Finish(absl::InvalidArgumentError(absl::StrCat(
          "request: the payload is not a valid ",
          request_->GetDescriptor()->full_name(),
          " (malformed protobuf, or a string field that is not UTF-8)")));
      return false;
    }
  }
  wire_response_ = wire_response;
  return true;
}

void VteServiceImpl::Call::Finish(const absl::Status& given) {
  absl::Status status = given;
  if (status.ok() && response_ != nullptr) {
    bool own_buffer = false;
    grpc::Status s =
        grpc::SerializationTraits<google::protobuf::Message>::Serialize(
            *response_, wire_response_, &own_buffer);
    if (!s.ok()) {
      status = absl::InternalError(
          absl::StrCat("response: cannot serialise: ", s.error_message()));
    }
  }
  if (ServingMetrics* m = service_->metrics()) {
    m->RecordRequest(rpc_, model_, status.code(), absl::Now() - start_);
  }
  if (!status.ok())
    service_->LogFailure(rpc_, model_, status, context_->peer());
  reactor_->Finish(ToGrpcStatus(status));
  std::lock_guard<std::mutex> lock(service_->in_flight_mu_);
  if (--service_->in_flight_ == 0) service_->idle_.notify_all();
}

void VteServiceImpl::LogFailure(Rpc rpc, const std::string& model,
                                const absl::Status& status,
                                const std::string& peer) const {
  int64_t suppressed = 0;
  if (!error_log_limiter_.Allow(&suppressed)) return;
  const bool server_fault = status.code() == absl::StatusCode::kInternal ||
                            status.code() == absl::StatusCode::kUnknown ||
                            status.code() == absl::StatusCode::kDataLoss;
  Log(server_fault ? LogLevel::kError : LogLevel::kWarning, "request_failed",
      {{"method", RpcName(rpc)},
       {"model", model},
       {"code", StatusCodeName(status.code())},
       {"error", status.message()},
       {"peer", peer},
       {"suppressed", suppressed}});
}

void VteServiceImpl::StartDraining() { draining_ = true; }

bool VteServiceImpl::WaitIdle(absl::Time deadline) const {
  std::unique_lock<std::mutex> lock(in_flight_mu_);
  return idle_.wait_until(lock, absl::ToChronoTime(deadline),
                          [&] { return in_flight_ == 0; });
}

int64_t VteServiceImpl::in_flight() const {
  std::lock_guard<std::mutex> lock(in_flight_mu_);
  return in_flight_;
}

bool VteServiceImpl::Admit(Call& call) const {
  if (!draining_) return true;
  call.Finish(absl::UnavailableError(
      "the server is draining (shutting down); retry elsewhere"));
  return false;
}

VteServiceImpl::VteServiceImpl(Options options)
    : options_(std::move(options)),
      error_log_limiter_(options_.config.error_logs_per_second()),
      streams_(std::make_unique<StreamRegistry>(this)) {}

VteServiceImpl::~VteServiceImpl() = default;

bool VteServiceImpl::Resolve(Call& call, const v1::ModelSpec& spec,
                             ServableRef* servable) const {
  call.set_model(spec.name());
  if (!Admit(call)) return false;
  if (auto s = ValidateModelSpec(spec); !s.ok()) {
    call.Finish(s);
    return false;
  }
  auto found = options_.repository->Get(spec.name(), spec.version());
  if (!found.ok()) {
    call.Finish(found.status());
    return false;
  }
  *servable = *std::move(found);
  return true;
}

template <typename Task, typename Request, typename Response>
grpc::ServerUnaryReactor* VteServiceImpl::SubmitToPool(
    Rpc rpc, grpc::CallbackServerContext* context,
    const grpc::ByteBuffer* wire_request, grpc::ByteBuffer* wire_response) {
  auto call = std::make_unique<Call>(this, rpc, context);
  grpc::ServerUnaryReactor* reactor = call->reactor();
  const Request* request;
  Response* response;
  if (!Parse(*call, wire_request, wire_response, &request, &response))
    return reactor;
  ServableRef servable;
  if (Resolve(*call, request->model_spec(), &servable)) {
    options_.pool
        ->Submit(std::make_unique<Task>(std::move(call), std::move(servable),
                                        request, response))
        .IgnoreError();  // a refused call was finished with the reason
  }
  return reactor;
}

grpc::ServerUnaryReactor* VteServiceImpl::Embed(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<EmbedTask, v1::EmbedRequest, v1::EmbedResponse>(
      Rpc::kEmbed, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::Classify(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  using Task = HeadTask<v1::ClassifyRequest, v1::ClassifyResponse>;
  return SubmitToPool<Task, v1::ClassifyRequest, v1::ClassifyResponse>(
      Rpc::kClassify, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::PredictReturn(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  using Task = HeadTask<v1::PredictReturnRequest, v1::PredictReturnResponse>;
  return SubmitToPool<Task, v1::PredictReturnRequest,
                      v1::PredictReturnResponse>(Rpc::kPredictReturn, context,
                                                 wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::Act(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<ActTask, v1::ActRequest, v1::ActResponse>(
      Rpc::kAct, context, wire_request, wire_response);
}

grpc::ServerUnaryReactor* VteServiceImpl::Search(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  return SubmitToPool<SearchTask, v1::SearchRequest, v1::SearchResponse>(
      Rpc::kSearch, context, wire_request, wire_response);
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
VteServiceImpl::StreamEmbed(grpc::CallbackServerContext* context) {
  return streams_->Open(context);
}

grpc::ServerUnaryReactor* VteServiceImpl::ListModels(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  Call call(this, Rpc::kListModels, context);
  grpc::ServerUnaryReactor* reactor = call.reactor();
  const v1::ListModelsRequest* request;
  v1::ListModelsResponse* response;
  if (!Parse(call, wire_request, wire_response, &request, &response))
    return reactor;
  if (!Admit(call)) return reactor;
  for (const ModelRepository::ModelState& m : options_.repository->List()) {
    v1::ModelSummary* s = response->add_models();
    s->set_name(m.name);
    s->set_env_id(m.env_id);
    s->set_latest_version(m.latest_version);
    for (const ModelRepository::VersionState& v : m.versions) {
      v1::ModelVersionStatus* vs = s->add_versions();
      vs->set_version(v.version);
      vs->set_state(v.available ? v1::ModelVersionStatus::AVAILABLE
                                : v1::ModelVersionStatus::FAILED);
      vs->set_error(v.error);
    }
  }
  call.Finish(absl::OkStatus());
  return reactor;
}

grpc::ServerUnaryReactor* VteServiceImpl::GetModelMetadata(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  Call call(this, Rpc::kGetModelMetadata, context);
  grpc::ServerUnaryReactor* reactor = call.reactor();
  const v1::GetModelMetadataRequest* request;
  v1::GetModelMetadataResponse* response;
  if (!Parse(call, wire_request, wire_response, &request, &response))
    return reactor;
  ServableRef servable;
  if (!Resolve(call, request->model_spec(), &servable)) return reactor;
  const v1::ModelManifest& m = servable.bundle->manifest();
  FillSpec(request->model_spec().name(), servable.version,
           response->mutable_model_spec());
  response->set_env_id(m.env_id());
  response->set_obs_dim(m.obs_dim());
  response->set_act_dim(m.act_dim());
  response->set_embedding_dim(m.embedding_dim());
  *response->mutable_level_names() = m.level_names();
  for (int64_t v :
       options_.repository->AvailableVersions(request->model_spec().name())) {
    response->add_loaded_versions(v);
  }
  *response->mutable_manifest() = m;
  const v1::ServerLimits& l = options_.config.limits();
  v1::ServingLimits* out = response->mutable_limits();
  out->set_max_steps_per_trajectory(l.max_steps_per_trajectory());
  out->set_max_trajectories_per_call(l.max_trajectories_per_call());
  out->set_max_states_per_call(l.max_states_per_call());
  out->set_max_total_steps_per_call(l.max_total_steps_per_call());
  out->set_max_message_bytes(l.max_message_bytes());
  out->set_max_search_k(l.max_search_k());
  out->set_max_streams(options_.config.streaming().max_streams());
  out->set_stream_idle_timeout_seconds(
      options_.config.streaming().idle_timeout_seconds());
  call.Finish(absl::OkStatus());
  return reactor;
}

grpc::ServerUnaryReactor* VteServiceImpl::ReloadModels(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* wire_request,
    grpc::ByteBuffer* wire_response) {
  auto call = std::make_shared<Call>(this, Rpc::kReloadModels, context);
  grpc::ServerUnaryReactor* reactor = call->reactor();
  const v1::ReloadModelsRequest* request;
  v1::ReloadModelsResponse* response;
  if (!Parse(*call, wire_request, wire_response, &request, &response))
    return reactor;
  if (!Admit(*call)) return reactor;
  // loading takes seconds: answer from the repository thread
  options_.repository->ReloadAsync(
      [call,
       response](absl::StatusOr<std::vector<ModelRepository::Change>> changes) {
        if (!changes.ok()) return call->Finish(changes.status());
        for (const ModelRepository::Change& c : *changes) {
          v1::ReloadModelsResponse::Change* out = response->add_changes();
          out->set_model(c.model);
          out->set_version(c.version);
          out->set_kind(ToProto(c.kind));
          out->set_error(c.error);
        }
        call->Finish(absl::OkStatus());
      });
  return reactor;
}

}  // namespace vte::serving
