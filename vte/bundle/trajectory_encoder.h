// The trajectory encoder of a loaded bundle, one class per manifest encoder
// kind behind one interface:
//   VTE            LOVE's skill logits into the VTE transformer (posterior
//                  mean and log-variance), with the VTE action decoder
//   VTE_MLP        the VTE transformer on per-step MLP(obs, action)
//                  features, with the VTE action decoder
//   SKILL_POOLING  LOVE's skill logits averaged over the valid steps (a point
//                  embedding, no decoder)
//   GCPC, GCPC_NR  the GCPC slot encoder with the return as goal token (or
//                  none), a point embedding without action decoder
// Every kind packs its inputs the same way: the manifest's preprocessing
// (time stride, step limit) and observation standardisation.
//
// Thread safety: every const method may be called concurrently (the modules
// are in eval mode and run under InferenceMode). No method throws: libtorch
// errors come back as Internal statuses prefixed with the method.
#ifndef VTE_BUNDLE_TRAJECTORY_ENCODER_H_
#define VTE_BUNDLE_TRAJECTORY_ENCODER_H_

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/models/trajectory_batch.h"
#include "vte/serving/servable.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// Raw (not z-scored) embeddings of N trajectories.
struct EncoderPosterior {
  torch::Tensor mu;      // [N, embedding_dim]
  torch::Tensor logvar;  // [N, embedding_dim]; zeros for a point embedding
};

class TrajectoryEncoder {
 public:
  virtual ~TrajectoryEncoder() = default;
  TrajectoryEncoder(const TrajectoryEncoder&) = delete;
  TrajectoryEncoder& operator=(const TrajectoryEncoder&) = delete;

  // Checks the trajectories (steps > 0, steps x obs_dim observations and
  // steps x act_dim actions; one reward per step for GCPC) and embeds them.
  // InvalidArgument naming the first bad trajectory.
  absl::StatusOr<EncoderPosterior> Embed(
      absl::Span<const TrajectoryInput> trajs) const;

  // The number of steps of a `steps`-step trajectory the encoder sees.
  int64_t EncodedSteps(int64_t steps) const;

  // Per trajectory [N], the action decoder's mean log p(a_t | x_t, e) over
  // the encoded steps, with e the given raw embedding (N x embedding_dim,
  // one per trajectory). Unimplemented for kinds without a decoder.
  virtual absl::StatusOr<torch::Tensor> ActionLogLikelihood(
      absl::Span<const TrajectoryInput> trajs,
      absl::Span<const float> embeddings) const;

  // The action decoder as a policy: actions [N, act_dim] for standardised
  // observations [N, obs_dim] and raw embeddings [N, embedding_dim];
  // tanh(mean) if `deterministic`, else a sample drawn from `gen`.
  // Unimplemented for kinds without a decoder.
  virtual absl::StatusOr<torch::Tensor> DecoderAct(
      const torch::Tensor& obs, const torch::Tensor& embeddings,
      bool deterministic, c10::optional<at::Generator> gen) const;

  // Embeds a synthetic 4-step trajectory (observations at the
  // standardisation mean, or zero; zero actions and rewards) so that the
  // first request does not pay for lazy initialisation. Returns its
  // posterior mean [1, embedding_dim] for warming what reads embeddings.
  absl::StatusOr<torch::Tensor> WarmUp() const;

 protected:
  explicit TrajectoryEncoder(const vte::v1::ModelManifest& manifest);

  // The kind's encoding of a packed batch; `trajs` are the inputs it was
  // packed from. Runs under InferenceMode and may throw c10::Error (Embed
  // catches it).
  virtual absl::StatusOr<EncoderPosterior> EncodeBatch(
      const TrajectoryBatch& batch,
      absl::Span<const TrajectoryInput> trajs) const = 0;

  // Checks the inputs and packs them as every kind sees them.
  absl::StatusOr<TrajectoryBatch> Pack(
      absl::Span<const TrajectoryInput> trajs) const;

  int64_t embedding_dim() const { return embedding_dim_; }
  // "<name> version <version>", for messages.
  const std::string& label() const { return label_; }

 private:
  int obs_dim_ = 0;
  int act_dim_ = 0;
  int64_t embedding_dim_ = 0;
  vte::v1::SequencePreprocessing preprocessing_;
  // Set only when the manifest standardises observations.
  std::optional<vte::v1::Standardization> observation_stats_;
  std::string label_;
};

// [N, embedding_dim] view (no copy) of N raw embeddings given row-major;
// the span must outlive the tensor. InvalidArgument if the size is not a
// positive multiple of embedding_dim.
absl::StatusOr<torch::Tensor> EmbeddingRows(absl::Span<const float> embeddings,
                                            int64_t embedding_dim);

// The files[] roles the manifest's encoder reads, in loading order ("love"
// and "vte" for VTE, "vte" for VTE_MLP, "love" for SKILL_POOLING, "gcpc" for
// GCPC and GCPC_NR; none for an unset encoder).
std::vector<std::string> EncoderFileRoles(
    const vte::v1::ModelManifest& manifest);

// Builds the encoder `manifest` describes from the weight files in
// `version_dir` (files[role].path): each file's saved dimensions are checked
// against the manifest first, so a disagreement names the manifest field,
// then the modules are loaded in eval mode. The manifest's encoder fields
// must be consistent with each other (the bundle loader checks them, and
// the file digests, before). InvalidArgument for a missing files[role], an
// unset encoder or weights that do not fit.
absl::StatusOr<std::unique_ptr<TrajectoryEncoder>> LoadTrajectoryEncoder(
    const vte::v1::ModelManifest& manifest, const std::string& version_dir);

}  // namespace vte

#endif  // VTE_BUNDLE_TRAJECTORY_ENCODER_H_
