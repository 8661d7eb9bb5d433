#include "vte/serving/inference_tasks.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "vte/search/search_index.h"
#include "vte/serving/bundle_call.h"
#include "vte/serving/ood_score.h"
#include "vte/serving/request_validation.h"
#include "vte/util/status_macros.h"

namespace vte::serving {
namespace {

using CallPtr = std::unique_ptr<VteServiceImpl::Call>;

// Batch kinds (InferencePool::BatchKey::kind).
constexpr int kEmbedKind = 1;
constexpr int kActDeterministicKind = 2;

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

// What a Classify, PredictReturn or Search request asks about: trajectories
// to embed first, or embeddings; exactly one is non-null.
struct EmbeddingSource {
  const v1::TrajectoryList* trajectories = nullptr;
  const v1::EmbeddingList* embeddings = nullptr;
};

// The input of a Classify or PredictReturn request.
template <typename Request>
absl::StatusOr<EmbeddingSource> HeadInput(const Request& request) {
  switch (request.input_case()) {
    case Request::kTrajectories:
      return EmbeddingSource{&request.trajectories(), nullptr};
    case Request::kEmbeddings:
      return EmbeddingSource{nullptr, &request.embeddings()};
    default:
      return absl::InvalidArgumentError(
          "input: set one of trajectories or embeddings");
  }
}

// The query of a Search request.
absl::StatusOr<EmbeddingSource> SearchQuery(const v1::SearchRequest& request) {
  switch (request.query_case()) {
    case v1::SearchRequest::kTrajectories:
      return EmbeddingSource{&request.trajectories(), nullptr};
    case v1::SearchRequest::kEmbeddings:
      return EmbeddingSource{nullptr, &request.embeddings()};
    default:
      return absl::InvalidArgumentError(
          "query: set one of trajectories or embeddings");
  }
}

// Raw embeddings, rows x embedding_dim: the request's own, or `computed`
// (posterior means) when the request gave trajectories.
struct EmbeddingRows {
  absl::Span<const float> values;
  int64_t rows = 0;
  std::vector<float> computed;
};

// The neighbours of each query, in query order.
void AddSearchResults(
    const std::vector<std::vector<SearchIndex::Hit>>& found,
    const google::protobuf::RepeatedPtrField<std::string>& level_names,
    v1::SearchResponse* response) {
  for (const auto& hits : found) {
    v1::SearchResult* result = response->add_results();
    for (const SearchIndex::Hit& h : hits) {
      v1::Neighbor* n = result->add_neighbors();
      n->set_trajectory_id(h.entry->id);
      n->set_distance(h.distance);
      n->set_level(h.entry->level);
      if (h.entry->level >= 0 && h.entry->level < level_names.size())
        n->set_level_name(level_names[h.entry->level]);
      n->set_episode_return(h.entry->episode_return);
      n->set_split(h.entry->split);
    }
  }
}

// A call whose work runs on the inference pool: the pool's view of it
// (deadline, cancellation, dropping) and what every task reads.
class PoolTask : public InferencePool::Task {
 public:
  PoolTask(CallPtr call, ServableRef servable)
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
  const v1::ModelManifest& manifest() const {
    return servable_.bundle->manifest();
  }
  int64_t version() const { return servable_.version; }
  const v1::ServerLimits& limits() const {
    return call_->service().config().limits();
  }
  InferencePool::BatchKey BatchKeyOf(int kind) const {
    return {servable_.bundle.get(), kind};
  }
  void RecordInference(Rpc rpc, int64_t rows, int64_t calls,
                       absl::Time start) const {
    if (ServingMetrics* m = call_->service().metrics()) {
      m->RecordInference(rpc, rows, calls, absl::Now() - start);
    }
  }
  void Finish(const absl::Status& status) { call_->Finish(status); }

  // `source` as raw embeddings: its trajectories validated and embedded
  // (their posterior means), or its embeddings validated.
  absl::Status EmbeddingsOf(const EmbeddingSource& source,
                            EmbeddingRows* out) const {
    if (source.trajectories != nullptr) {
      std::vector<TrajectoryInput> views;
      std::vector<float> logvar;
      VTE_RETURN_IF_ERROR(
          ValidateTrajectories(source.trajectories->trajectories(), manifest(),
                               limits(), "trajectories.trajectories", &views));
      VTE_RETURN_IF_ERROR(CallBundle("Embed", [&] {
        return bundle().Embed(views, &out->computed, &logvar);
      }));
      VTE_RETURN_IF_ERROR(CheckAnswerSize(
          "Embed", out->computed.size(),
          static_cast<int64_t>(views.size()) * manifest().embedding_dim()));
      out->values = out->computed;
      out->rows = views.size();
      return absl::OkStatus();
    }
    VTE_RETURN_IF_ERROR(ValidateEmbeddings(*source.embeddings, manifest(),
                                           limits(), "embeddings"));
    out->values = absl::Span<const float>(source.embeddings->values().data(),
                                          source.embeddings->values_size());
    out->rows = source.embeddings->count();
    return absl::OkStatus();
  }

 private:
  CallPtr call_;
  ServableRef servable_;
};

// A task for one call of `Request` answered into `Response`.
template <typename Request, typename Response>
class RequestTask : public PoolTask {
 public:
  RequestTask(CallPtr call, ServableRef servable, const Request* request,
              Response* response)
      : PoolTask(std::move(call), std::move(servable)),
        request_(request),
        response_(response) {}

 protected:
  const Request& request() const { return *request_; }
  Response* response() const { return response_; }

 private:
  const Request* request_;
  Response* response_;
};

// A task that always runs alone: Answer fills the response, and the call
// finishes with what it returns.
template <typename Request, typename Response>
class UnbatchedTask : public RequestTask<Request, Response> {
 public:
  using RequestTask<Request, Response>::RequestTask;
  void Run(absl::Span<InferencePool::Task* const>) final {
    this->Finish(Answer());
  }

 protected:
  virtual absl::Status Answer() = 0;
};

class EmbedTask final
    : public RequestTask<v1::EmbedRequest, v1::EmbedResponse> {
 public:
  using RequestTask::RequestTask;

  InferencePool::BatchKey batch_key() const override {
    return BatchKeyOf(kEmbedKind);
  }
  int64_t batch_rows() const override { return request().trajectories_size(); }

  void Run(absl::Span<InferencePool::Task* const> batch) override {
    // validate each call; run the valid ones as one forward pass
    std::vector<EmbedTask*> valid;
    std::vector<TrajectoryInput> all;
    for (InferencePool::Task* t : batch) {
      auto* task = static_cast<EmbedTask*>(t);
      if (absl::Status s = task->Validate(); !s.ok()) {
        task->Finish(s);
        continue;
      }
      valid.push_back(task);
      all.insert(all.end(), task->views_.begin(), task->views_.end());
    }
    if (valid.empty()) return;
    std::vector<float> mu, logvar;
    const absl::Time start = absl::Now();
    absl::Status s =
        CallBundle("Embed", [&] { return bundle().Embed(all, &mu, &logvar); });
    RecordInference(Rpc::kEmbed, all.size(), valid.size(), start);
    const int64_t dim = manifest().embedding_dim();
    const int64_t values = static_cast<int64_t>(all.size()) * dim;
    if (s.ok()) s = CheckAnswerSize("Embed", mu.size(), values);
    if (s.ok()) s = CheckAnswerSize("Embed", logvar.size(), values);
    // scatter: each call's rows, in batch order
    int64_t first = 0;
    for (EmbedTask* task : valid) {
      const int64_t n = task->views_.size();
      task->Finish(s.ok() ? task->Answer(absl::MakeConstSpan(mu).subspan(
                                             first * dim, n * dim),
                                         absl::MakeConstSpan(logvar).subspan(
                                             first * dim, n * dim))
                          : s);
      first += n;
    }
  }

 private:
  // Checks this call's trajectories into views_.
  absl::Status Validate() {
    VTE_RETURN_IF_ERROR(ValidateTrajectories(request().trajectories(),
                                             manifest(), limits(),
                                             "trajectories", &views_));
    if (request().with_ood_score() && !manifest().has_ood()) {
      return absl::FailedPreconditionError(absl::StrCat(
          "with_ood_score: ", manifest().name(), " version ", version(),
          " has no out-of-distribution calibration (manifest.ood)"));
    }
    return absl::OkStatus();
  }

  // The response from this call's posteriors (one row per view).
  absl::Status Answer(absl::Span<const float> mu,
                      absl::Span<const float> logvar) {
    std::vector<float> scores;
    if (request().with_ood_score())
      VTE_RETURN_IF_ERROR(ScoreOod(mu, logvar, &scores));
    const int64_t dim = manifest().embedding_dim();
    v1::EmbedResponse* r = response();
    FillSpec(request().model_spec().name(), version(), r->mutable_model_spec());
    r->set_embedding_dim(dim);
    const int64_t n = views_.size();
    r->mutable_embeddings()->Reserve(n);
    for (int64_t i = 0; i < n; ++i) {
      v1::Embedding* e = r->add_embeddings();
      CopyInto(mu.data() + i * dim, dim, e->mutable_mean());
      CopyInto(logvar.data() + i * dim, dim, e->mutable_log_variance());
      if (!scores.empty()) {
        *e->mutable_ood() = DescribeOodScore(scores[i], manifest().ood());
      }
    }
    return absl::OkStatus();
  }

  // The manifest's OOD score of each view.
  absl::Status ScoreOod(absl::Span<const float> mu,
                        absl::Span<const float> logvar,
                        std::vector<float>* scores) const {
    const v1::OodCalibration& c = manifest().ood();
    VTE_RETURN_IF_ERROR(CallBundle("OodScores", [&] {
      return ComputeOodScores(bundle(), views_, mu, logvar, c.score(), c,
                              scores);
    }));
    if (scores->size() != views_.size())
      return absl::InternalError("OodScores: wrong number of scores");
    return absl::OkStatus();
  }

  std::vector<TrajectoryInput> views_;
};

class ClassifyTask final
    : public UnbatchedTask<v1::ClassifyRequest, v1::ClassifyResponse> {
 public:
  using UnbatchedTask::UnbatchedTask;

 private:
  absl::Status Answer() override {
    const absl::Time start = absl::Now();
    VTE_ASSIGN_OR_RETURN(const EmbeddingSource source, HeadInput(request()));
    EmbeddingRows in;
    VTE_RETURN_IF_ERROR(EmbeddingsOf(source, &in));
    v1::ClassifyResponse* r = response();
    FillSpec(request().model_spec().name(), version(), r->mutable_model_spec());
    std::vector<float> probabilities;
    absl::Status s = CallBundle("Classify", [&] {
      return bundle().Classify(in.values, &probabilities);
    });
    RecordInference(Rpc::kClassify, in.rows, 1, start);
    const int levels = manifest().level_names_size();
    if (s.ok())
      s = CheckAnswerSize("Classify", probabilities.size(), in.rows * levels);
    if (!s.ok()) return s;
    *r->mutable_level_names() = manifest().level_names();
    r->mutable_classifications()->Reserve(in.rows);
    for (int64_t i = 0; i < in.rows; ++i) {
      DescribeClassification(
          absl::MakeConstSpan(probabilities).subspan(i * levels, levels),
          manifest(), r->add_classifications());
    }
    return absl::OkStatus();
  }
};

class PredictReturnTask final
    : public UnbatchedTask<v1::PredictReturnRequest,
                           v1::PredictReturnResponse> {
 public:
  using UnbatchedTask::UnbatchedTask;

 private:
  absl::Status Answer() override {
    const absl::Time start = absl::Now();
    VTE_ASSIGN_OR_RETURN(const EmbeddingSource source, HeadInput(request()));
    EmbeddingRows in;
    VTE_RETURN_IF_ERROR(EmbeddingsOf(source, &in));
    v1::PredictReturnResponse* r = response();
    FillSpec(request().model_spec().name(), version(), r->mutable_model_spec());
    std::vector<float> returns;
    absl::Status s = CallBundle("PredictReturn", [&] {
      return bundle().PredictReturn(in.values, &returns);
    });
    RecordInference(Rpc::kPredictReturn, in.rows, 1, start);
    if (s.ok()) s = CheckAnswerSize("PredictReturn", returns.size(), in.rows);
    if (!s.ok()) return s;
    CopyInto(returns.data(), in.rows, r->mutable_returns());
    return absl::OkStatus();
  }
};

class ActTask final : public RequestTask<v1::ActRequest, v1::ActResponse> {
 public:
  using RequestTask::RequestTask;

  // sampled calls keep their own seed, so only deterministic ones merge
  InferencePool::BatchKey batch_key() const override {
    if (request().sample()) return {};
    return BatchKeyOf(kActDeterministicKind);
  }
  int64_t batch_rows() const override {
    return std::max(1, request().num_states());
  }

  void Run(absl::Span<InferencePool::Task* const> batch) override {
    std::vector<ActTask*> valid;
    int64_t rows = 0;
    for (InferencePool::Task* t : batch) {
      auto* task = static_cast<ActTask*>(t);
      absl::Status s = ValidateActRequest(task->request(), manifest(), limits(),
                                          &task->broadcast_);
      if (!s.ok()) {
        task->Finish(s);
        continue;
      }
      valid.push_back(task);
      rows += task->request().num_states();
    }
    if (valid.empty()) return;
    absl::Span<const float> states, embeddings;
    Gather(valid, rows, &states, &embeddings);
    // (this worker's buffer, reused from call to call)
    thread_local std::vector<float> actions;
    const v1::ActRequest& first = valid.front()->request();
    const absl::Time start = absl::Now();
    absl::Status s = CallBundle("Act", [&] {
      return bundle().Act(states, embeddings, !first.sample(), first.seed(),
                          &actions);
    });
    RecordInference(Rpc::kAct, rows, valid.size(), start);
    const int64_t act_dim = manifest().act_dim();
    if (s.ok()) s = CheckAnswerSize("Act", actions.size(), rows * act_dim);
    // broadcast: each call's actions, in batch order
    int64_t first_row = 0;
    for (ActTask* task : valid) {
      const int64_t n = task->request().num_states();
      if (s.ok()) {
        task->FillResponse(absl::MakeConstSpan(actions).subspan(
            first_row * act_dim, n * act_dim));
      }
      task->Finish(s);
      first_row += n;
    }
  }

 private:
  // The states and their embeddings (one per state) of `valid`'s `rows`
  // states: a lone call's own arrays when it has one embedding per state,
  // else gathered into this worker's buffers, reused from call to call,
  // with a broadcast embedding repeated for each of its call's states.
  void Gather(absl::Span<ActTask* const> valid, int64_t rows,
              absl::Span<const float>* states,
              absl::Span<const float>* embeddings) const {
    if (valid.size() == 1 && !valid.front()->broadcast_) {
      const v1::ActRequest& r = valid.front()->request();
      *states = absl::Span<const float>(r.states().data(), r.states_size());
      *embeddings =
          absl::Span<const float>(r.embeddings().data(), r.embeddings_size());
      return;
    }
    thread_local std::vector<float> state_buffer, embedding_buffer;
    state_buffer.clear();
    embedding_buffer.clear();
    state_buffer.reserve(rows * manifest().obs_dim());
    embedding_buffer.reserve(rows * manifest().embedding_dim());
    for (const ActTask* task : valid) {
      const v1::ActRequest& r = task->request();
      state_buffer.insert(state_buffer.end(), r.states().begin(),
                          r.states().end());
      const int copies = task->broadcast_ ? r.num_states() : 1;
      for (int i = 0; i < copies; ++i) {
        embedding_buffer.insert(embedding_buffer.end(), r.embeddings().begin(),
                                r.embeddings().end());
      }
    }
    *states = state_buffer;
    *embeddings = embedding_buffer;
  }

  void FillResponse(absl::Span<const float> actions) {
    v1::ActResponse* r = response();
    FillSpec(request().model_spec().name(), version(), r->mutable_model_spec());
    r->set_act_dim(manifest().act_dim());
    CopyInto(actions.data(), actions.size(), r->mutable_actions());
  }

  bool broadcast_ = false;
};

// Search: embeds trajectory queries first, then looks the queries up in
// the bundle's index.
class SearchTask final
    : public UnbatchedTask<v1::SearchRequest, v1::SearchResponse> {
 public:
  using UnbatchedTask::UnbatchedTask;

 private:
  absl::Status Answer() override {
    VTE_RETURN_IF_ERROR(ValidateSearchK(request().k(), limits()));
    const SearchIndex* index = bundle().search_index();
    if (index == nullptr) {
      return absl::FailedPreconditionError(absl::StrCat(
          manifest().name(), " version ", version(),
          " has no search index (build one with vte-trainer index)"));
    }
    const absl::Time start = absl::Now();
    VTE_ASSIGN_OR_RETURN(const EmbeddingSource source, SearchQuery(request()));
    EmbeddingRows queries;
    VTE_RETURN_IF_ERROR(EmbeddingsOf(source, &queries));
    const auto found = index->Search(queries.values, request().k());
    RecordInference(Rpc::kSearch, queries.rows, 1, start);
    v1::SearchResponse* r = response();
    FillSpec(request().model_spec().name(), version(), r->mutable_model_spec());
    r->set_index_kind(index->kind());
    r->set_index_size(index->size());
    AddSearchResults(found, manifest().level_names(), r);
    return absl::OkStatus();
  }
};

}  // namespace

void DescribeClassification(absl::Span<const float> probabilities,
                            const v1::ModelManifest& manifest,
                            v1::Classification* out) {
  const int best = static_cast<int>(
      std::max_element(probabilities.begin(), probabilities.end()) -
      probabilities.begin());
  out->set_level(best);
  out->set_level_name(manifest.level_names(best));
  CopyInto(probabilities.data(), probabilities.size(),
           out->mutable_probabilities());
}

std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    CallPtr call, ServableRef servable, const v1::EmbedRequest* request,
    v1::EmbedResponse* response) {
  return std::make_unique<EmbedTask>(std::move(call), std::move(servable),
                                     request, response);
}

std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    CallPtr call, ServableRef servable, const v1::ClassifyRequest* request,
    v1::ClassifyResponse* response) {
  return std::make_unique<ClassifyTask>(std::move(call), std::move(servable),
                                        request, response);
}

std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    CallPtr call, ServableRef servable, const v1::PredictReturnRequest* request,
    v1::PredictReturnResponse* response) {
  return std::make_unique<PredictReturnTask>(
      std::move(call), std::move(servable), request, response);
}

std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    CallPtr call, ServableRef servable, const v1::ActRequest* request,
    v1::ActResponse* response) {
  return std::make_unique<ActTask>(std::move(call), std::move(servable),
                                   request, response);
}

std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    CallPtr call, ServableRef servable, const v1::SearchRequest* request,
    v1::SearchResponse* response) {
  return std::make_unique<SearchTask>(std::move(call), std::move(servable),
                                      request, response);
}

}  // namespace vte::serving
