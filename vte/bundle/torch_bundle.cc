// LoadBundle and the torch implementation behind the torch-free Bundle
// interface: manifest checks, digest checks, then the modules (the encoder
// of the manifest's kind, the heads, the policy), each weight file checked
// against the manifest's dimensions before it is loaded.
#include "vte/bundle/torch_bundle.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "vte/bundle/saved_weight_dims.h"
#include "vte/bundle/trajectory_encoder.h"
#include "vte/math/ood_statistics.h"
#include "vte/models/gcpc.h"
#include "vte/models/heads.h"
#include "vte/models/task_action_box.h"
#include "vte/nn/module_archive.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/rl/conditioning_table.h"
#include "vte/search/search_index.h"
#include "vte/serving/servable.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

std::vector<int64_t> Hidden(int layers, int width) {
  return std::vector<int64_t>(static_cast<size_t>(std::max(layers, 0)), width);
}

// The last path component of `dir`, ignoring trailing slashes.
std::string FolderName(std::string dir) {
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  return fs::path(dir).filename().string();
}

absl::Status CheckStats(const vte::v1::Standardization& s, int dim,
                        const std::string& field) {
  if (s.mean_size() != dim || s.std_size() != dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        kManifestFile, ": ", field, " needs ", dim, " means and stds, has ",
        s.mean_size(), " and ", s.std_size()));
  }
  for (int i = 0; i < dim; ++i) {
    if (!std::isfinite(s.mean(i)) || !(s.std(i) > 0) ||
        !std::isfinite(s.std(i))) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": ", field, " entry ", i,
                       " must be finite with a positive std"));
    }
  }
  return absl::OkStatus();
}

bool IsGcpc(const ModelManifest& m) {
  return m.encoder() == ModelManifest::GCPC ||
         m.encoder() == ModelManifest::GCPC_NR;
}

// Act is answered by files["policy"] (conditional IQ-Learn, or GCPC's
// behaviour-cloned policy; both pi(a | x, conditioning)).
bool UsesPolicyFile(const ModelManifest& m) {
  return m.act_policy() == ModelManifest::CONDITIONAL_IQ ||
         m.act_policy() == ModelManifest::BEHAVIOUR_CLONING;
}

// GCPC / GCPC-NR: the gcpc config fits the encoder and the embedding size.
absl::Status CheckGcpcManifest(const ModelManifest& m) {
  if (!m.has_gcpc()) {
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": gcpc must be set for encoder ",
                     ModelManifest::Encoder_Name(m.encoder())));
  }
  if (absl::Status s = ValidateGcpcConfig(m.gcpc()); !s.ok())
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": ", s.message()));
  if (m.gcpc().use_return() != (m.encoder() == ModelManifest::GCPC)) {
    return absl::InvalidArgumentError(absl::StrCat(
        kManifestFile, ": gcpc.use_return must be ",
        m.encoder() == ModelManifest::GCPC ? "true" : "false", " for encoder ",
        ModelManifest::Encoder_Name(m.encoder())));
  }
  if (GcpcEmbeddingDim(m.gcpc()) != m.embedding_dim()) {
    return absl::InvalidArgumentError(absl::StrCat(
        kManifestFile, ": embedding_dim is ", m.embedding_dim(),
        " but gcpc.num_slots x gcpc.slot_dim is ", GcpcEmbeddingDim(m.gcpc())));
  }
  return absl::OkStatus();
}

absl::Status CheckManifest(const ModelManifest& m, const std::string& folder) {
  auto missing = [](const std::string& field) {
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": ", field, " must be set"));
  };
  if (m.name().empty()) return missing("name");
  if (m.version() <= 0) return missing("version");
  int64_t folder_version = 0;
  if (!absl::SimpleAtoi(folder, &folder_version) ||
      folder_version != m.version()) {
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": version ", m.version(),
                     " differs from the folder name \"", folder, "\""));
  }
  if (m.env_id().empty()) return missing("env_id");
  if (m.obs_dim() <= 0) return missing("obs_dim");
  if (m.act_dim() <= 0) return missing("act_dim");
  if (m.level_names_size() == 0) return missing("level_names");
  if (m.embedding_dim() <= 0) return missing("embedding_dim");
  switch (m.encoder()) {
    case ModelManifest::VTE:
    case ModelManifest::VTE_MLP:
    case ModelManifest::SKILL_POOLING:
      break;
    case ModelManifest::GCPC:
    case ModelManifest::GCPC_NR:
      VTE_RETURN_IF_ERROR(CheckGcpcManifest(m));
      break;
    default:
      return missing("encoder");
  }
  const auto& pre = m.preprocessing();
  if (pre.time_stride() <= 0)
    return missing("preprocessing.time_stride (positive)");
  if (pre.max_steps() <= 0)
    return missing("preprocessing.max_steps (positive)");
  if (pre.standardize_observations()) {
    VTE_RETURN_IF_ERROR(
        CheckStats(m.observation_stats(), m.obs_dim(), "observation_stats"));
  }
  if (m.has_embedding_stats()) {
    VTE_RETURN_IF_ERROR(
        CheckStats(m.embedding_stats(), m.embedding_dim(), "embedding_stats"));
  }
  if (IsGcpc(m)) {
    // checked above
  } else if (m.encoder() != ModelManifest::SKILL_POOLING) {
    const auto want = m.encoder() == ModelManifest::VTE
                          ? vte::v1::VteConfig::SKILL_LOGITS
                          : vte::v1::VteConfig::OBS_ACTION_MLP;
    if (m.vte().input() != want) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": vte.input must be ",
                       vte::v1::VteConfig::Input_Name(want), " for encoder ",
                       ModelManifest::Encoder_Name(m.encoder())));
    }
    if (m.vte().embedding_dim() != m.embedding_dim()) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": embedding_dim is ", m.embedding_dim(),
                       " but vte.embedding_dim is ", m.vte().embedding_dim()));
    }
  } else if (m.love().num_skills() != m.embedding_dim()) {
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": embedding_dim is ", m.embedding_dim(),
                     " but a skill-pooling embedding has love.num_skills = ",
                     m.love().num_skills(), " dimensions"));
  }
  if (m.act_policy() == ModelManifest::VTE_DECODER &&
      (m.encoder() == ModelManifest::SKILL_POOLING || IsGcpc(m))) {
    return absl::InvalidArgumentError(absl::StrCat(
        kManifestFile, ": act_policy VTE_DECODER needs a VTE encoder"));
  }
  if (absl::Status s = CheckManifestActionBox(m); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(kManifestFile, ": ", s.message()));
  }
  if (m.has_search_index() && m.files().count("search_index") == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        kManifestFile,
        ": search_index is set but files[search_index] is missing"));
  }
  if (m.has_ood()) {
    if (absl::Status s = ValidateOodCalibration(m.ood(), m.embedding_dim());
        !s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": ", s.message()));
    }
    if (m.ood().score() == vte::v1::OodCalibration::ACTION_NLL &&
        (m.encoder() == ModelManifest::SKILL_POOLING || IsGcpc(m))) {
      return absl::InvalidArgumentError(absl::StrCat(
          kManifestFile, ": ood.score ACTION_NLL needs a VTE decoder"));
    }
  }
  if (UsesPolicyFile(m)) {
    auto conditioning = ActConditioningOf(m);
    if (!conditioning.ok()) {
      return absl::Status(
          conditioning.status().code(),
          absl::StrCat(kManifestFile, ": ", conditioning.status().message()));
    }
    if (m.act_hidden() <= 0 || m.act_layers() <= 0)
      return missing("act_hidden and act_layers");
    if (*conditioning != ModelManifest::ONE_HOT_LEVEL &&
        !m.has_embedding_stats())
      return missing("embedding_stats");
  }
  return absl::OkStatus();
}

// Width of the conditional policy's conditioning input.
int64_t PolicyConditioningDim(const ModelManifest& m) {
  return m.act_conditioned_on() == ModelManifest::ONE_HOT_LEVEL
             ? m.level_names_size()
             : m.embedding_dim();
}

// Checks size and digest of every weight file; returns the absolute paths by
// role.
absl::Status CheckFiles(const ModelManifest& m, const std::string& dir) {
  for (const auto& [role, ref] : m.files()) {
    const fs::path rel(ref.path());
    if (ref.path().empty() || rel.is_absolute() ||
        rel.lexically_normal().string().rfind("..", 0) == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": files[", role, "].path \"", ref.path(),
                       "\" must be relative to the version folder"));
    }
    const absl::Status verified =
        VerifyFileDigest(dir + "/" + ref.path(), ref.size(), ref.fnv1a64());
    if (!verified.ok()) {
      return absl::Status(verified.code(),
                          absl::StrCat(kManifestFile, " files[", role,
                                       "]: ", verified.message()));
    }
  }
  return absl::OkStatus();
}

// The servable: one trajectory encoder, the two heads and (for CONDITIONAL_IQ
// or BEHAVIOUR_CLONING) the conditional policy; a VTE_DECODER policy is the
// encoder's own decoder.
class TorchBundle : public Bundle {
 public:
  struct Passkey {};
  TorchBundle(Passkey, ModelManifest manifest)
      : manifest_(std::move(manifest)) {}

  absl::Status LoadModules(const std::string& dir);

  const ModelManifest& manifest() const override { return manifest_; }
  absl::Status Embed(absl::Span<const TrajectoryInput> trajs,
                     std::vector<float>* mu,
                     std::vector<float>* logvar) const override;
  absl::Status Classify(absl::Span<const float> embeddings,
                        std::vector<float>* probabilities) const override;
  absl::Status PredictReturn(absl::Span<const float> embeddings,
                             std::vector<float>* returns) const override;
  absl::Status Act(absl::Span<const float> states,
                   absl::Span<const float> embeddings, bool deterministic,
                   uint64_t seed, std::vector<float>* actions) const override;
  absl::Status ActionLogLikelihood(
      absl::Span<const TrajectoryInput> trajs,
      absl::Span<const float> embeddings,
      std::vector<float>* log_likelihoods) const override;
  int64_t EncodedSteps(int64_t steps) const override {
    return encoder_->EncodedSteps(steps);
  }
  const SearchIndex* search_index() const override {
    return search_index_.get();
  }
  absl::Status WarmUp() const override;

 private:
  std::string FilePath(const std::string& dir, const std::string& role) const {
    return dir + "/" + manifest_.files().at(role).path();
  }
  absl::Status LoadHeads(const std::string& dir);
  absl::Status LoadPolicy(const std::string& dir);
  absl::Status LoadSearchIndex(const std::string& dir);
  // [N, embedding_dim] from a flat span; InvalidArgument if it does not fit.
  absl::StatusOr<torch::Tensor> EmbeddingTensor(
      absl::Span<const float> embeddings) const {
    return EmbeddingRows(embeddings, manifest_.embedding_dim());
  }

  ModelManifest manifest_;
  std::unique_ptr<const TrajectoryEncoder> encoder_;
  // mutable: the holders' forward methods are non-const, but in eval mode
  // under InferenceMode they do not change the modules (thread-safe).
  mutable Head classifier_{nullptr};
  mutable Head regressor_{nullptr};
  mutable SquashedGaussianActor policy_{nullptr};  // when UsesPolicyFile
  torch::Tensor obs_mean_, obs_std_;               // empty unless standardising
  torch::Tensor emb_mean_, emb_std_;  // empty without embedding_stats
  std::unique_ptr<SearchIndex> search_index_;
};

torch::Tensor StatsTensor(
    const google::protobuf::RepeatedField<float>& values) {
  return torch::tensor(std::vector<float>(values.begin(), values.end()));
}

absl::Status TorchBundle::LoadModules(const std::string& dir) {
  const ModelManifest& m = manifest_;
  // every file is checked for presence before any is read
  std::vector<std::string> roles = {"classifier", "regressor"};
  for (std::string& role : EncoderFileRoles(m))
    roles.push_back(std::move(role));
  if (UsesPolicyFile(m)) roles.push_back("policy");
  for (const auto& role : roles) {
    if (m.files().count(role) == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(kManifestFile, ": files[", role, "] is missing"));
    }
  }
  VTE_ASSIGN_OR_RETURN(encoder_, LoadTrajectoryEncoder(m, dir));
  VTE_RETURN_IF_ERROR(LoadHeads(dir));
  if (UsesPolicyFile(m)) VTE_RETURN_IF_ERROR(LoadPolicy(dir));
  if (m.preprocessing().standardize_observations()) {
    obs_mean_ = StatsTensor(m.observation_stats().mean());
    obs_std_ = StatsTensor(m.observation_stats().std());
  }
  if (m.has_embedding_stats()) {
    emb_mean_ = StatsTensor(m.embedding_stats().mean());
    emb_std_ = StatsTensor(m.embedding_stats().std());
  }
  if (m.has_search_index()) VTE_RETURN_IF_ERROR(LoadSearchIndex(dir));
  return absl::OkStatus();
}

absl::Status TorchBundle::LoadHeads(const std::string& dir) {
  const ModelManifest& m = manifest_;
  const int64_t e_dim = m.embedding_dim();
  const std::vector<int64_t> hidden(m.heads().hidden().begin(),
                                    m.heads().hidden().end());
  for (const auto& [role, out_dim, head] :
       {std::tuple<std::string, int64_t, Head*>{
            "classifier", m.level_names_size(), &classifier_},
        {"regressor", 1, &regressor_}}) {
    const std::string path = FilePath(dir, role);
    VTE_RETURN_IF_ERROR(
        CheckSavedDim(path, "input_mean", 0, e_dim, 0, "embedding_dim"));
    if (role == "classifier") {
      VTE_RETURN_IF_ERROR(CheckSavedDim(path, "target_mean", 0, out_dim, 0,
                                        "level_names (count)"));
    }
    auto loaded = LoadHead(path, e_dim, hidden, out_dim);
    if (!loaded.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "files[", role, "] does not fit the manifest (",
          "heads.hidden, embedding_dim): ", loaded.status().message()));
    }
    *head = *loaded;
  }
  return absl::OkStatus();
}

absl::Status TorchBundle::LoadPolicy(const std::string& dir) {
  const ModelManifest& m = manifest_;
  const std::string path = FilePath(dir, "policy");
  const int64_t cond_dim = PolicyConditioningDim(m);
  VTE_RETURN_IF_ERROR(
      CheckSavedDim(path, "net.0.weight", 1, m.obs_dim(), cond_dim, "obs_dim"));
  SquashedGaussianActor policy(m.obs_dim() + cond_dim, m.act_dim(),
                               Hidden(m.act_layers(), m.act_hidden()));
  VTE_RETURN_IF_ERROR(LoadModuleChecked(
      *policy, "the policy", path,
      " (act_hidden / act_layers / act_dim of the manifest)"));
  const ActionBox box = ManifestActionBox(m);
  policy->SetActionBox(box.low, box.high);
  policy_ = policy;
  return absl::OkStatus();
}

absl::Status TorchBundle::LoadSearchIndex(const std::string& dir) {
  const ModelManifest& m = manifest_;
  const std::string path = FilePath(dir, "search_index");
  VTE_ASSIGN_OR_RETURN(SearchIndexData data, ReadSearchIndexFile(path));
  if (data.dim != m.embedding_dim() ||
      static_cast<int64_t>(data.entries.size()) != m.search_index().entries()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": ", data.entries.size(), " entries of ", data.dim,
                     " dims, the manifest says search_index.entries = ",
                     m.search_index().entries(),
                     " and embedding_dim = ", m.embedding_dim()));
  }
  auto index = SearchIndex::Create(
      std::move(data), m.search_index(),
      m.has_embedding_stats() ? &m.embedding_stats() : nullptr);
  if (!index.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": ", index.status().message()));
  }
  search_index_ = *std::move(index);
  return absl::OkStatus();
}

void CopyOut(const torch::Tensor& t, std::vector<float>* out) {
  const torch::Tensor c = t.to(torch::kFloat32).contiguous();
  out->assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// Runs a servable call's torch work in inference mode; an exception from
// libtorch (a shape it refuses, say) becomes Internal("<call>: <message>")
// instead of reaching the server's worker thread.
template <typename Body>
absl::Status InferenceCall(absl::string_view call, Body&& body) {
  try {
    torch::InferenceMode guard;
    return body();
  } catch (const c10::Error& e) {
    return absl::InternalError(
        absl::StrCat(call, ": ", e.what_without_backtrace()));
  }
}

absl::Status TorchBundle::Embed(absl::Span<const TrajectoryInput> trajs,
                                std::vector<float>* mu,
                                std::vector<float>* logvar) const {
  return InferenceCall("Embed", [&]() -> absl::Status {
    VTE_ASSIGN_OR_RETURN(const EncoderPosterior q, encoder_->Embed(trajs));
    CopyOut(q.mu, mu);
    CopyOut(q.logvar, logvar);
    return absl::OkStatus();
  });
}

absl::Status TorchBundle::ActionLogLikelihood(
    absl::Span<const TrajectoryInput> trajs, absl::Span<const float> embeddings,
    std::vector<float>* log_likelihoods) const {
  return InferenceCall("ActionLogLikelihood", [&]() -> absl::Status {
    VTE_ASSIGN_OR_RETURN(const torch::Tensor per_trajectory,
                         encoder_->ActionLogLikelihood(trajs, embeddings));
    CopyOut(per_trajectory, log_likelihoods);
    return absl::OkStatus();
  });
}

absl::Status TorchBundle::Classify(absl::Span<const float> embeddings,
                                   std::vector<float>* probabilities) const {
  return InferenceCall("Classify", [&]() -> absl::Status {
    VTE_ASSIGN_OR_RETURN(torch::Tensor e, EmbeddingTensor(embeddings));
    // the head standardises its input itself (heads.h)
    CopyOut(torch::softmax(classifier_->forward(e), -1), probabilities);
    return absl::OkStatus();
  });
}

absl::Status TorchBundle::PredictReturn(absl::Span<const float> embeddings,
                                        std::vector<float>* returns) const {
  return InferenceCall("PredictReturn", [&]() -> absl::Status {
    VTE_ASSIGN_OR_RETURN(torch::Tensor e, EmbeddingTensor(embeddings));
    // the head maps back through its own target statistics (heads.h)
    CopyOut(regressor_->forward(e).reshape({-1}), returns);
    return absl::OkStatus();
  });
}

absl::Status TorchBundle::Act(absl::Span<const float> states,
                              absl::Span<const float> embeddings,
                              bool deterministic, uint64_t seed,
                              std::vector<float>* actions) const {
  if (manifest_.act_policy() == ModelManifest::ACT_POLICY_UNSPECIFIED) {
    return absl::FailedPreconditionError(
        absl::StrCat(manifest_.name(), " version ", manifest_.version(),
                     " has no policy (act_policy unset)"));
  }
  const int64_t obs_dim = manifest_.obs_dim();
  return InferenceCall("Act", [&]() -> absl::Status {
    VTE_ASSIGN_OR_RETURN(torch::Tensor e, EmbeddingTensor(embeddings));
    const int64_t n = e.size(0);
    if (static_cast<int64_t>(states.size()) != n * obs_dim) {
      return absl::InvalidArgumentError(absl::StrCat(
          "states: ", states.size(), " values are not ", n, " x ", obs_dim));
    }
    torch::Tensor x = torch::from_blob(const_cast<float*>(states.data()),
                                       {n, obs_dim}, torch::kFloat32);
    // the decoder and the policy see observations as training gave them
    if (obs_mean_.defined()) x = (x - obs_mean_) / obs_std_;
    // (a deterministic call needs no generator; making one costs ~1 us)
    c10::optional<at::Generator> gen;
    if (!deterministic) gen = at::detail::createCPUGenerator(seed);
    torch::Tensor a;
    if (manifest_.act_policy() == ModelManifest::VTE_DECODER) {
      VTE_ASSIGN_OR_RETURN(a, encoder_->DecoderAct(x, e, deterministic, gen));
    } else {
      // the policy's conditioning: the z-scored embedding, or (Known-Abl)
      // the one-hot level the classifier reads from it
      const torch::Tensor cond =
          manifest_.act_conditioned_on() == ModelManifest::ONE_HOT_LEVEL
              ? torch::one_hot(classifier_->forward(e).argmax(-1),
                               manifest_.level_names_size())
                    .to(torch::kFloat32)
              : (e - emb_mean_) / emb_std_;
      const torch::Tensor in = torch::cat({x, cond}, -1);
      a = deterministic ? policy_->DeterministicInference(in)
                        : policy_->forward(in, gen).action;
    }
    CopyOut(a, actions);
    return absl::OkStatus();
  });
}

absl::Status TorchBundle::WarmUp() const {
  VTE_ASSIGN_OR_RETURN(const torch::Tensor e, encoder_->WarmUp());
  std::vector<float> mu, out;
  VTE_RETURN_IF_ERROR(InferenceCall("WarmUp", [&]() -> absl::Status {
    CopyOut(e, &mu);
    return absl::OkStatus();
  }));
  VTE_RETURN_IF_ERROR(Classify(mu, &out));
  VTE_RETURN_IF_ERROR(PredictReturn(mu, &out));
  if (manifest_.act_policy() != ModelManifest::ACT_POLICY_UNSPECIFIED) {
    // the state the encoder warmed up on: the observation mean, or zero
    std::vector<float> state(manifest_.obs_dim(), 0.0f);
    if (obs_mean_.defined()) {
      for (int d = 0; d < manifest_.obs_dim(); ++d)
        state[d] = manifest_.observation_stats().mean(d);
    }
    VTE_RETURN_IF_ERROR(
        Act(state, mu, /*deterministic=*/false, /*seed=*/1, &out));
  }
  return absl::OkStatus();
}

}  // namespace

namespace internal {

absl::StatusOr<std::unique_ptr<Bundle>> LoadBundleAs(
    const std::string& version_dir, const std::string& folder_name) {
  const std::string manifest_path = version_dir + "/" + kManifestFile;
  VTE_ASSIGN_OR_RETURN(ModelManifest manifest,
                       ReadTextProto<ModelManifest>(manifest_path));
  if (absl::Status s = CheckManifest(manifest, folder_name); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(version_dir, "/", s.message()));
  }
  VTE_RETURN_IF_ERROR(CheckFiles(manifest, version_dir));
  if (UsesPolicyFile(manifest)) {
    // versions published before the enum name their conditioning; from here
    // on (and in every version exported from this one) the enum says it
    manifest.set_act_conditioned_on(*ActConditioningOf(manifest));
    manifest.clear_act_conditioning();
  }
  auto bundle = std::make_unique<TorchBundle>(TorchBundle::Passkey{},
                                              std::move(manifest));
  if (absl::Status s = bundle->LoadModules(version_dir); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(version_dir, ": ", s.message()));
  }
  return bundle;
}

}  // namespace internal

absl::StatusOr<std::unique_ptr<Bundle>> LoadBundle(
    const std::string& version_dir) {
  return internal::LoadBundleAs(version_dir, FolderName(version_dir));
}

}  // namespace vte
