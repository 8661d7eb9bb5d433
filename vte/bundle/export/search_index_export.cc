#include "vte/bundle/export/search_index_export.h"

#include <functional>

#include "absl/strings/str_cat.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/search/search_index.h"
#include "vte/serving/servable.h"
#include "vte/train/file_ref.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

constexpr char kIndexFile[] = "search_index.bin";

// Applies `edit` to the manifest, writes it and checks that it loads.
absl::Status UpdateManifest(
    const std::string& dir,
    const std::function<absl::Status(vte::v1::ModelManifest*)>& edit) {
  const std::string path = dir + "/manifest.pbtxt";
  VTE_ASSIGN_OR_RETURN(vte::v1::ModelManifest m,
                       ReadTextProto<vte::v1::ModelManifest>(path));
  VTE_RETURN_IF_ERROR(edit(&m));
  VTE_RETURN_IF_ERROR(WriteTextProto(path, m));
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> check, LoadBundle(dir));
  return check->WarmUp();
}

}  // namespace

absl::StatusOr<vte::v1::SearchIndexInfo> AddSearchIndex(
    const std::string& dir, const std::string& dataset_path,
    const SearchIndexOptions& options) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> bundle, LoadBundle(dir));
  VTE_ASSIGN_OR_RETURN(TrajectoryDataset ds, ReadDataset(dataset_path));
  const auto& m = bundle->manifest();
  if (ds.attrs.obs_dim != m.obs_dim() || ds.attrs.act_dim != m.act_dim()) {
    return absl::InvalidArgumentError(
        absl::StrCat(dataset_path, " has obs_dim ", ds.attrs.obs_dim,
                     " / act_dim ", ds.attrs.act_dim, ", the bundle takes ",
                     m.obs_dim(), " / ", m.act_dim()));
  }
  VTE_ASSIGN_OR_RETURN(DatasetEmbeddings emb,
                       EmbedDataset(*bundle, ds, options.batch_size));
  SearchIndexData data;
  data.dim = emb.dim;
  data.embeddings = emb.mu;
  for (int e : emb.episodes) {
    const EpisodeInfo& info = ds.episodes[e];
    data.entries.push_back({e, static_cast<int32_t>(info.level),
                            static_cast<int32_t>(info.split),
                            static_cast<float>(info.ret)});
  }
  VTE_RETURN_IF_ERROR(WriteSearchIndexFile(dir + "/" + kIndexFile, data));
  VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(dir + "/" + kIndexFile));
  VTE_ASSIGN_OR_RETURN(const uint64_t dataset_digest,
                       FileFnv1a64(dataset_path));

  vte::v1::SearchIndexInfo info;
  info.set_dataset_path(dataset_path);
  info.set_dataset_fnv1a64(dataset_digest);
  info.set_entries(static_cast<int64_t>(data.entries.size()));
  info.set_exact_below(options.exact_below);
  info.set_hnsw_m(options.hnsw.m);
  info.set_hnsw_ef_construction(options.hnsw.ef_construction);
  info.set_hnsw_ef_search(options.hnsw.ef_search);
  VTE_RETURN_IF_ERROR(UpdateManifest(dir, [&](vte::v1::ModelManifest* out) {
    (*out->mutable_files())["search_index"] = FileRefFor(kIndexFile, bytes);
    *out->mutable_search_index() = info;
    return absl::OkStatus();
  }));
  return info;
}

absl::Status SetOodCalibration(const std::string& dir,
                               const vte::v1::OodCalibration& calibration) {
  return UpdateManifest(dir, [&](vte::v1::ModelManifest* out) {
    *out->mutable_ood() = calibration;
    return absl::OkStatus();
  });
}

}  // namespace vte
