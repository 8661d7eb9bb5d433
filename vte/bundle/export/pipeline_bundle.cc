#include "vte/bundle/export/pipeline_bundle.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/util/version_folders.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

absl::StatusOr<BundleParts> PipelineBundleParts(const std::string& encoder_dir,
                                                const std::string& heads_dir,
                                                const std::string& love_dir,
                                                bool skill_pooling) {
  BundleParts parts;
  VTE_ASSIGN_OR_RETURN(ModelManifest run, ReadTextProto<ModelManifest>(
                                              encoder_dir + "/model.pbtxt"));
  VTE_ASSIGN_OR_RETURN(ModelManifest heads, ReadTextProto<ModelManifest>(
                                                heads_dir + "/heads.pbtxt"));
  ModelManifest& m = parts.manifest;
  m = run;
  m.clear_files();
  m.clear_provenance();
  m.clear_name();
  m.clear_version();
  *m.mutable_heads() = heads.heads();
  m.set_return_mean(heads.return_mean());
  m.set_return_std(heads.return_std());
  *m.mutable_metrics() = heads.metrics();
  if (skill_pooling) {
    // the embedding is the mean skill logits: no VAE, no decoder
    m.set_encoder(ModelManifest::SKILL_POOLING);
    m.set_embedding_dim(heads.embedding_dim());
    m.clear_embedding_stats();
    m.clear_vte();
    m.set_act_policy(ModelManifest::ACT_POLICY_UNSPECIFIED);
    m.clear_act_conditioned_on();
    m.clear_act_hidden();
    m.clear_act_layers();
  } else if (m.encoder() == ModelManifest::GCPC ||
             m.encoder() == ModelManifest::GCPC_NR) {
    // the encoder and its behaviour-cloned policy, no LOVE
    parts.weight_files["gcpc"] = encoder_dir + "/gcpc.pt";
    parts.weight_files["policy"] = encoder_dir + "/policy.pt";
  } else {
    parts.weight_files["vte"] = encoder_dir + "/vte.pt";
  }
  if (m.encoder() == ModelManifest::VTE ||
      m.encoder() == ModelManifest::SKILL_POOLING)
    parts.weight_files["love"] = love_dir + "/love.pt";
  parts.weight_files["classifier"] = heads_dir + "/classifier.pt";
  parts.weight_files["regressor"] = heads_dir + "/regressor.pt";
  parts.dataset_path = run.provenance().dataset_path();
  parts.seeds.insert(run.provenance().seeds().begin(),
                     run.provenance().seeds().end());
  return parts;
}

std::string FindExportedVersion(const BundleParts& parts,
                                const std::string& models_root,
                                const std::string& name) {
  auto folders = ListVersionFolders((fs::path(models_root) / name).string());
  if (!folders.ok()) return "";
  std::map<std::string, uint64_t> digests;
  for (const auto& [role, path] : parts.weight_files) {
    auto digest = FileFnv1a64(path);
    if (!digest.ok()) return "";
    digests[role] = *digest;
  }
  for (auto v = folders->rbegin(); v != folders->rend(); ++v) {
    const std::string& dir = v->path;
    auto m = ReadTextProto<ModelManifest>(dir + "/manifest.pbtxt");
    if (!m.ok()) continue;
    const bool same = std::all_of(
        digests.begin(), digests.end(), [&](const auto& role_digest) {
          auto it = m->files().find(role_digest.first);
          return it != m->files().end() &&
                 it->second.fnv1a64() == role_digest.second;
        });
    if (same) return dir;
  }
  return "";
}

}  // namespace vte
