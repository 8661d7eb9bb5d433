// A loaded model bundle (one version of one model): the encoder (LOVE + VTE,
// VTE-MLP, skill pooling or GCPC), the downstream heads and the policy that
// answers Act, behind a torch-free interface so that the serving layer
// compiles without libtorch headers.
//
// Thread safety: every const method may be called concurrently from many
// threads (the modules are in eval mode and run under InferenceMode).
#ifndef VTE_SERVING_SERVABLE_H_
#define VTE_SERVING_SERVABLE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

class SearchIndex;  // vte/search/search_index.h

// A trajectory for inference: row-major steps x obs_dim and steps x act_dim,
// and the steps rewards (empty = not given; only a GCPC encoder reads them,
// as its goal token is the return, and needs them).
struct TrajectoryInput {
  absl::Span<const float> obs;
  absl::Span<const float> act;
  int64_t steps = 0;
  absl::Span<const float> rewards;
};

class Bundle {
 public:
  virtual ~Bundle() = default;

  virtual const vte::v1::ModelManifest& manifest() const = 0;

  // Posterior mean and log-variance per trajectory, N x embedding_dim each,
  // in the model's raw (not z-scored) embedding space (a GCPC embedding is a
  // point: log-variance 0). Inputs are assumed validated (dims, finite,
  // 0 < steps, rewards for GCPC); returns InvalidArgument otherwise.
  virtual absl::Status Embed(absl::Span<const TrajectoryInput> trajs,
                             std::vector<float>* mu,
                             std::vector<float>* logvar) const = 0;

  // Level probabilities, N x level_names.size(), from raw embeddings.
  virtual absl::Status Classify(absl::Span<const float> embeddings,
                                std::vector<float>* probabilities) const = 0;

  // Predicted return per embedding.
  virtual absl::Status PredictReturn(absl::Span<const float> embeddings,
                                     std::vector<float>* returns) const = 0;

  // Actions for N states, each with its raw embedding: N x act_dim in
  // [-1, 1]. Sampled actions use `seed` (same seed, same actions).
  virtual absl::Status Act(absl::Span<const float> states,
                           absl::Span<const float> embeddings,
                           bool deterministic, uint64_t seed,
                           std::vector<float>* actions) const = 0;

  // Per trajectory, the decoder's mean log-likelihood log p(a_t | x_t, e)
  // over the steps the encoder sees (after preprocessing), with e the given
  // raw embedding (one per trajectory). Unimplemented without a decoder.
  virtual absl::Status ActionLogLikelihood(
      absl::Span<const TrajectoryInput> trajs,
      absl::Span<const float> embeddings,
      std::vector<float>* log_likelihoods) const {
    (void)trajs, (void)embeddings, (void)log_likelihoods;
    return absl::UnimplementedError("this model has no decoder");
  }

  // The number of steps of a `steps`-step trajectory the encoder sees (after
  // the manifest's preprocessing). Embed of a growing trajectory can only
  // change when this does.
  virtual int64_t EncodedSteps(int64_t steps) const { return steps; }

  // The dataset search index (manifest.search_index), or nullptr.
  virtual const SearchIndex* search_index() const { return nullptr; }

  // Runs every method once on synthetic inputs (first-request latency is
  // paid here, off the request path).
  virtual absl::Status WarmUp() const = 0;
};

}  // namespace vte

#endif  // VTE_SERVING_SERVABLE_H_
