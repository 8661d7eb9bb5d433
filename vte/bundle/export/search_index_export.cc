#include "vte/bundle/export/search_index_export.h"

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <map>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/bundle/export/bundle_export.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/search/search_index.h"
#include "vte/serving/servable.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/util/version_folders.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

// Publishes the next version of the model at `dir` with its files, plus
// `extra_files` (role -> source path), after `edit` of the manifest.
absl::StatusOr<PublishedVersion> PublishNextVersion(
    const std::string& dir,
    const std::map<std::string, std::string>& extra_files,
    const std::function<void(vte::v1::ModelManifest*)>& edit) {
  VTE_ASSIGN_OR_RETURN(
      vte::v1::ModelManifest m,
      ReadTextProto<vte::v1::ModelManifest>(dir + "/manifest.pbtxt"));
  const std::string models_root = RepositoryOfVersion(dir);
  BundleParts parts;
  for (const auto& [role, ref] : m.files()) {
    parts.weight_files[role] = dir + "/" + ref.path();
  }
  for (const auto& [role, source] : extra_files) {
    parts.weight_files[role] = source;
  }
  m.clear_files();
  edit(&m);
  const std::string name = m.name();
  parts.manifest = std::move(m);
  VTE_ASSIGN_OR_RETURN(const int64_t version,
                       ExportBundle(parts, models_root, name, 0));
  return PublishedVersion{version,
                          absl::StrCat(models_root, "/", name, "/", version)};
}

}  // namespace

absl::StatusOr<SearchIndexPublished> AddSearchIndex(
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
  // the index is written beside the model's versions, then copied into the
  // new version by the exporter
  const std::string staged = (fs::path(ModelBaseOfVersion(dir)) /
                              absl::StrCat(".search_index.", getpid(), ".bin"))
                                 .string();
  VTE_RETURN_IF_ERROR(WriteSearchIndexFile(staged, data));
  struct RemoveStaged {
    std::string path;
    ~RemoveStaged() {
      std::error_code ec;
      fs::remove(path, ec);
    }
  } remove_staged{staged};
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
  VTE_ASSIGN_OR_RETURN(PublishedVersion published,
                       PublishNextVersion(dir, {{"search_index", staged}},
                                          [&](vte::v1::ModelManifest* out) {
                                            *out->mutable_search_index() = info;
                                          }));
  return SearchIndexPublished{std::move(published), std::move(info)};
}

absl::StatusOr<PublishedVersion> SetOodCalibration(
    const std::string& dir, const vte::v1::OodCalibration& calibration) {
  return PublishNextVersion(dir, {}, [&](vte::v1::ModelManifest* out) {
    *out->mutable_ood() = calibration;
  });
}

}  // namespace vte
