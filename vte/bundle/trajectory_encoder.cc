#include "vte/bundle/trajectory_encoder.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/bundle/saved_weight_dims.h"
#include "vte/models/gcpc.h"
#include "vte/models/love.h"
#include "vte/models/task_action_box.h"
#include "vte/models/vte.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::ModelManifest;

absl::Status InternalTorchError(const char* method, const c10::Error& e) {
  return absl::InternalError(
      absl::StrCat(method, ": ", e.what_without_backtrace()));
}

absl::StatusOr<Love> LoadManifestLove(const ModelManifest& m,
                                      const std::string& path) {
  VTE_RETURN_IF_ERROR(
      CheckSavedDim(path, "obs_encoder.weight", 1, m.obs_dim(), 0, "obs_dim"));
  VTE_RETURN_IF_ERROR(CheckSavedDim(path, "action_encoder.weight", 1,
                                    m.act_dim(), 0, "act_dim"));
  auto love = LoadLove(path, m.obs_dim(), m.act_dim(), m.love());
  if (!love.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "files[love] does not fit the manifest: ", love.status().message()));
  }
  return *love;
}

absl::StatusOr<Vte> LoadManifestVte(const ModelManifest& m,
                                    const std::string& path) {
  const int64_t e_dim = m.embedding_dim();
  VTE_RETURN_IF_ERROR(
      CheckSavedDim(path, "mu_head.weight", 0, e_dim, 0, "embedding_dim"));
  VTE_RETURN_IF_ERROR(CheckSavedDim(path, "decoder.net.0.weight", 1,
                                    m.obs_dim(), e_dim, "obs_dim"));
  if (m.vte().input() == vte::v1::VteConfig::OBS_ACTION_MLP) {
    VTE_RETURN_IF_ERROR(CheckSavedDim(path, "obs_action_mlp.0.weight", 1,
                                      m.act_dim(), m.obs_dim(), "act_dim"));
  } else {
    VTE_RETURN_IF_ERROR(CheckSavedDim(path, "skill_mlp.0.weight", 1,
                                      m.love().num_skills(), 0,
                                      "love.num_skills"));
  }
  VteDims dims;
  dims.obs_dim = m.obs_dim();
  dims.act_dim = m.act_dim();
  dims.num_skills = m.love().num_skills();
  auto vte = LoadVte(path, m.vte(), dims);
  if (!vte.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "files[vte] does not fit the manifest: ", vte.status().message()));
  }
  if ((*vte)->decoder()->act_dim() != m.act_dim()) {
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": act_dim disagrees with ", path));
  }
  // (the manifest's box was checked when the manifest was read)
  const ActionBox box = ManifestActionBox(m);
  (*vte)->decoder()->SetActionBox(box.low, box.high);
  return *vte;
}

absl::StatusOr<Gcpc> LoadManifestGcpc(const ModelManifest& m,
                                      const std::string& path) {
  VTE_RETURN_IF_ERROR(
      CheckSavedDim(path, "obs_embed.weight", 1, m.obs_dim(), 0, "obs_dim"));
  VTE_RETURN_IF_ERROR(CheckSavedDim(path, "slots", 0, m.gcpc().num_slots(), 0,
                                    "gcpc.num_slots"));
  VTE_RETURN_IF_ERROR(CheckSavedDim(path, "bottleneck.weight", 0,
                                    m.gcpc().slot_dim(), 0, "gcpc.slot_dim"));
  auto gcpc = LoadGcpc(path, m.gcpc(), GcpcDims{m.obs_dim(), m.act_dim()});
  if (!gcpc.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "files[gcpc] does not fit the manifest: ", gcpc.status().message()));
  }
  return *gcpc;
}

// The VTE transformer and its action decoder; the two VTE kinds differ only
// in the per-step features it reads.
class VteEncoderBase : public TrajectoryEncoder {
 public:
  absl::StatusOr<torch::Tensor> ActionLogLikelihood(
      absl::Span<const TrajectoryInput> trajs,
      absl::Span<const float> embeddings) const override {
    try {
      torch::InferenceMode guard;
      VTE_ASSIGN_OR_RETURN(const TrajectoryBatch batch, Pack(trajs));
      VTE_ASSIGN_OR_RETURN(torch::Tensor e,
                           EmbeddingRows(embeddings, embedding_dim()));
      if (e.size(0) != batch.batch()) {
        return absl::InvalidArgumentError(
            "ActionLogLikelihood: one embedding per trajectory needed");
      }
      const torch::Tensor per_step = vte_->DecoderLogProb(
          batch.obs, e.unsqueeze(1).expand({-1, batch.steps(), -1}), batch.act);
      return MaskedMean(per_step.unsqueeze(-1), batch.mask).reshape({-1});
    } catch (const c10::Error& e) {
      return InternalTorchError("ActionLogLikelihood", e);
    }
  }

  absl::StatusOr<torch::Tensor> DecoderAct(
      const torch::Tensor& obs, const torch::Tensor& embeddings,
      bool deterministic, c10::optional<at::Generator> gen) const override {
    try {
      torch::InferenceMode guard;
      return vte_->Act(obs, embeddings, deterministic, gen);
    } catch (const c10::Error& e) {
      return InternalTorchError("Act", e);
    }
  }

 protected:
  VteEncoderBase(const ModelManifest& m, Vte vte)
      : TrajectoryEncoder(m), vte_(std::move(vte)) {}

  // [B, T, vte feature_dim] for the batch.
  virtual torch::Tensor Features(const TrajectoryBatch& batch) const = 0;

  absl::StatusOr<EncoderPosterior> EncodeBatch(
      const TrajectoryBatch& batch,
      absl::Span<const TrajectoryInput>) const override {
    const VtePosterior q = vte_->Encode(Features(batch), batch.mask);
    return EncoderPosterior{q.mu, q.logvar};
  }

 private:
  // mutable: the holders' forward methods are non-const, but in eval mode
  // under InferenceMode they do not change the modules.
  mutable Vte vte_;
};

// VTE: LOVE's skill and boundary logits as the VTE's features.
class LoveVteEncoder final : public VteEncoderBase {
 public:
  LoveVteEncoder(const ModelManifest& m, Love love, Vte vte)
      : VteEncoderBase(m, std::move(vte)), love_(std::move(love)) {}

 private:
  torch::Tensor Features(const TrajectoryBatch& batch) const override {
    const SkillLogits s = love_->Extract(batch);
    return SkillLogitFeatures(s.skill_logits, s.boundary_logits);
  }

  mutable Love love_;
};

// VTE-MLP: (observation, action) per step as the VTE's features.
class VteMlpEncoder final : public VteEncoderBase {
 public:
  VteMlpEncoder(const ModelManifest& m, Vte vte)
      : VteEncoderBase(m, std::move(vte)) {}

 private:
  torch::Tensor Features(const TrajectoryBatch& batch) const override {
    return ObsActionFeatures(batch);
  }
};

// Skill pooling: the mean of LOVE's skill logits, a point embedding.
class SkillPoolingEncoder final : public TrajectoryEncoder {
 public:
  SkillPoolingEncoder(const ModelManifest& m, Love love)
      : TrajectoryEncoder(m), love_(std::move(love)) {}

 private:
  absl::StatusOr<EncoderPosterior> EncodeBatch(
      const TrajectoryBatch& batch,
      absl::Span<const TrajectoryInput>) const override {
    const SkillLogits s = love_->Extract(batch);
    torch::Tensor mu = SkillPoolingEmbedding(s.skill_logits, batch.mask);
    torch::Tensor logvar = torch::zeros_like(mu);
    return EncoderPosterior{std::move(mu), std::move(logvar)};
  }

  mutable Love love_;
};

// GCPC / GCPC-NR: the slot encoder's bottleneck, a point embedding.
class GcpcEncoder final : public TrajectoryEncoder {
 public:
  GcpcEncoder(const ModelManifest& m, Gcpc gcpc)
      : TrajectoryEncoder(m),
        gcpc_(std::move(gcpc)),
        reads_returns_(m.encoder() == ModelManifest::GCPC) {}

 private:
  absl::StatusOr<EncoderPosterior> EncodeBatch(
      const TrajectoryBatch& batch,
      absl::Span<const TrajectoryInput> trajs) const override {
    VTE_ASSIGN_OR_RETURN(const torch::Tensor returns, Returns(trajs));
    torch::Tensor mu = gcpc_->Embed(batch.obs, batch.mask, returns);
    torch::Tensor logvar = torch::zeros_like(mu);
    return EncoderPosterior{std::move(mu), std::move(logvar)};
  }

  // The goal input: each trajectory's return, the sum of its rewards (all
  // given steps, before preprocessing: the return-to-go at step 0). GCPC-NR
  // reads none (zeros).
  absl::StatusOr<torch::Tensor> Returns(
      absl::Span<const TrajectoryInput> trajs) const {
    std::vector<float> returns(trajs.size(), 0.0f);
    if (!reads_returns_) return torch::tensor(returns);
    for (size_t i = 0; i < trajs.size(); ++i) {
      const TrajectoryInput& t = trajs[i];
      if (static_cast<int64_t>(t.rewards.size()) != t.steps) {
        return absl::InvalidArgumentError(absl::StrCat(
            "trajectory ", i, ": rewards has ", t.rewards.size(),
            " values; a GCPC model needs one per step (", t.steps, ")"));
      }
      double sum = 0;
      for (float r : t.rewards) sum += r;
      returns[i] = static_cast<float>(sum);
    }
    return torch::tensor(returns);
  }

  mutable Gcpc gcpc_;
  const bool reads_returns_;
};

}  // namespace

TrajectoryEncoder::TrajectoryEncoder(const ModelManifest& manifest)
    : obs_dim_(manifest.obs_dim()),
      act_dim_(manifest.act_dim()),
      embedding_dim_(manifest.embedding_dim()),
      preprocessing_(manifest.preprocessing()),
      label_(absl::StrCat(manifest.name(), " version ", manifest.version())) {
  if (preprocessing_.standardize_observations()) {
    observation_stats_ = manifest.observation_stats();
  }
}

absl::StatusOr<TrajectoryBatch> TrajectoryEncoder::Pack(
    absl::Span<const TrajectoryInput> trajs) const {
  if (trajs.empty()) return absl::InvalidArgumentError("no trajectories");
  std::vector<TrajectoryView> views;
  views.reserve(trajs.size());
  for (size_t i = 0; i < trajs.size(); ++i) {
    const TrajectoryInput& t = trajs[i];
    if (t.steps <= 0 ||
        static_cast<int64_t>(t.obs.size()) != t.steps * obs_dim_ ||
        static_cast<int64_t>(t.act.size()) != t.steps * act_dim_) {
      return absl::InvalidArgumentError(absl::StrCat(
          "trajectory ", i, ": needs steps > 0 and steps x ", obs_dim_,
          " observations and steps x ", act_dim_, " actions"));
    }
    views.push_back({t.obs, t.act, t.steps});
  }
  return PackTrajectories(
      views, obs_dim_, act_dim_, preprocessing_,
      observation_stats_.has_value() ? &*observation_stats_ : nullptr);
}

absl::StatusOr<EncoderPosterior> TrajectoryEncoder::Embed(
    absl::Span<const TrajectoryInput> trajs) const {
  try {
    torch::InferenceMode guard;
    VTE_ASSIGN_OR_RETURN(const TrajectoryBatch batch, Pack(trajs));
    return EncodeBatch(batch, trajs);
  } catch (const c10::Error& e) {
    return InternalTorchError("Embed", e);
  }
}

int64_t TrajectoryEncoder::EncodedSteps(int64_t steps) const {
  return PreprocessedLength(steps, preprocessing_);
}

absl::StatusOr<torch::Tensor> TrajectoryEncoder::ActionLogLikelihood(
    absl::Span<const TrajectoryInput>, absl::Span<const float>) const {
  return absl::UnimplementedError(absl::StrCat(label_, " has no VTE decoder"));
}

absl::StatusOr<torch::Tensor> TrajectoryEncoder::DecoderAct(
    const torch::Tensor&, const torch::Tensor&, bool,
    c10::optional<at::Generator>) const {
  return absl::UnimplementedError(
      absl::StrCat(label_, " has no VTE decoder to act with"));
}

absl::StatusOr<torch::Tensor> TrajectoryEncoder::WarmUp() const {
  const int64_t steps = 4;
  std::vector<float> obs(steps * obs_dim_, 0.0f), act(steps * act_dim_, 0.0f);
  if (observation_stats_.has_value()) {
    for (int64_t t = 0; t < steps; ++t)
      for (int d = 0; d < obs_dim_; ++d)
        obs[t * obs_dim_ + d] = observation_stats_->mean(d);
  }
  const std::vector<float> rewards(steps, 0.0f);
  const TrajectoryInput traj{obs, act, steps, rewards};
  VTE_ASSIGN_OR_RETURN(EncoderPosterior q, Embed({traj}));
  return q.mu;
}

absl::StatusOr<torch::Tensor> EmbeddingRows(absl::Span<const float> embeddings,
                                            int64_t embedding_dim) {
  if (embeddings.empty() || embeddings.size() % embedding_dim != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("embeddings: ", embeddings.size(), " values are not N x ",
                     embedding_dim));
  }
  const int64_t n = static_cast<int64_t>(embeddings.size()) / embedding_dim;
  return torch::from_blob(const_cast<float*>(embeddings.data()),
                          {n, embedding_dim}, torch::kFloat32);
}

std::vector<std::string> EncoderFileRoles(const ModelManifest& manifest) {
  switch (manifest.encoder()) {
    case ModelManifest::VTE:
      return {"love", "vte"};
    case ModelManifest::VTE_MLP:
      return {"vte"};
    case ModelManifest::SKILL_POOLING:
      return {"love"};
    case ModelManifest::GCPC:
    case ModelManifest::GCPC_NR:
      return {"gcpc"};
    default:
      return {};
  }
}

absl::StatusOr<std::unique_ptr<TrajectoryEncoder>> LoadTrajectoryEncoder(
    const ModelManifest& m, const std::string& version_dir) {
  for (const std::string& role : EncoderFileRoles(m)) {
    if (m.files().count(role) == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": files[", role, "] is missing"));
    }
  }
  auto path = [&](const std::string& role) {
    return version_dir + "/" + m.files().at(role).path();
  };
  std::unique_ptr<TrajectoryEncoder> encoder;
  switch (m.encoder()) {
    case ModelManifest::VTE: {
      VTE_ASSIGN_OR_RETURN(Love love, LoadManifestLove(m, path("love")));
      VTE_ASSIGN_OR_RETURN(Vte vte, LoadManifestVte(m, path("vte")));
      encoder = std::make_unique<LoveVteEncoder>(m, love, vte);
      break;
    }
    case ModelManifest::VTE_MLP: {
      VTE_ASSIGN_OR_RETURN(Vte vte, LoadManifestVte(m, path("vte")));
      encoder = std::make_unique<VteMlpEncoder>(m, vte);
      break;
    }
    case ModelManifest::SKILL_POOLING: {
      VTE_ASSIGN_OR_RETURN(Love love, LoadManifestLove(m, path("love")));
      encoder = std::make_unique<SkillPoolingEncoder>(m, love);
      break;
    }
    case ModelManifest::GCPC:
    case ModelManifest::GCPC_NR: {
      VTE_ASSIGN_OR_RETURN(Gcpc gcpc, LoadManifestGcpc(m, path("gcpc")));
      encoder = std::make_unique<GcpcEncoder>(m, gcpc);
      break;
    }
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": encoder must be set"));
  }
  return encoder;
}

}  // namespace vte
