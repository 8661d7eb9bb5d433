#include "vte/models/pipeline_stages.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "google/protobuf/util/message_differencer.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/env/tasks.h"
#include "vte/models/gcpc_training.h"
#include "vte/models/vte_training.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/gcpc_config.pb.h"

namespace vte {
namespace {

using vte::v1::ModelManifest;
using vte::v1::PipelineConfig;
using vte::v1::VteConfig;

constexpr PipelineEncoder kEncoders[] = {
    {ModelManifest::VTE, "", "VTE", "vte", "heads_vte", true, false},
    {ModelManifest::VTE_MLP, "vte-mlp", "VTE-MLP", "vte_mlp", "heads_vte_mlp",
     false, false},
    {ModelManifest::SKILL_POOLING, "skill-pooling", "skill pooling", "vte",
     "heads_skill_pooling", true, false},
    {ModelManifest::GCPC, "gcpc", "GCPC", "gcpc", "heads_gcpc", false, true},
    {ModelManifest::GCPC_NR, "gcpc-nr", "GCPC-NR", "gcpc_nr", "heads_gcpc_nr",
     false, true},
};

// A PipelineConfig and the dataset it is for (the same task).
struct StageInputs {
  PipelineConfig config;
  TrajectoryDataset data;
};

absl::StatusOr<StageInputs> LoadInputs(const std::string& config_path,
                                       const std::string& dataset_path) {
  StageInputs in;
  VTE_ASSIGN_OR_RETURN(in.config, ReadTextProto<PipelineConfig>(config_path));
  auto env_id = DatasetTaskId(in.config.env());
  if (!env_id.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        config_path, ": PipelineConfig.env ", env_id.status().message()));
  }
  VTE_ASSIGN_OR_RETURN(in.data, ReadDataset(dataset_path));
  if (in.data.attrs.env_id != *env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(dataset_path, " is for ", in.data.attrs.env_id, ", ",
                     config_path, " for ", *env_id));
  }
  return in;
}

absl::Status InFile(const std::string& path, const absl::Status& s) {
  return s.ok() ? s
                : absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
}

// The run options of an epoch-based trainer (VTE, GCPC: the same fields).
template <typename RunOptions>
RunOptions EpochRunOptions(const StageOptions& options) {
  RunOptions run;
  run.out_dir = options.out_dir;
  run.resume = options.resume;
  run.stop_after_epochs = static_cast<int>(options.stop_after);
  run.progress = options.progress;
  run.command_line = options.command_line;
  return run;
}

// `love_path` may name love.pt or the LOVE run folder holding it.
std::string LoveRunDir(const std::string& path) {
  std::filesystem::path p(path);
  return p.extension() == ".pt" ? p.parent_path().string() : path;
}

// The frozen extractor's features for VTE, with the preprocessing and
// observation statistics it was trained with.
absl::Status UseFrozenLove(const std::string& love_path,
                           const std::string& config_path,
                           const std::string& dataset_path,
                           VteTrainingInputs* in) {
  VTE_ASSIGN_OR_RETURN(TrainedLove love,
                       LoadTrainedLove(LoveRunDir(love_path)));
  const ModelManifest& lm = love.manifest;
  if (lm.obs_dim() != in->dims.obs_dim || lm.act_dim() != in->dims.act_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        love_path, " was trained for other dimensions than ", dataset_path));
  }
  if (!google::protobuf::util::MessageDifferencer::Equals(
          lm.preprocessing(), in->config.preprocessing())) {
    return absl::InvalidArgumentError(
        absl::StrCat(config_path, ": preprocessing differs from the one ",
                     love_path, " was trained with"));
  }
  in->obs_stats = lm.observation_stats();
  *in->config.mutable_love() = lm.love();
  in->dims.num_skills = lm.love().num_skills();
  in->love_path = love_path;
  in->features = FrozenLoveFeatures(love.love);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PipelineEncoder> PipelineEncoderFromFlag(
    absl::string_view flag) {
  for (const PipelineEncoder& e : kEncoders)
    if (flag == e.flag) return e;
  return absl::InvalidArgumentError(absl::StrCat(
      "--baseline must be vte-mlp, skill-pooling, gcpc or gcpc-nr, got ",
      flag));
}

absl::StatusOr<LoveTrainingResult> RunLoveStage(const std::string& config_path,
                                                const std::string& dataset_path,
                                                const StageOptions& options) {
  VTE_ASSIGN_OR_RETURN(StageInputs in, LoadInputs(config_path, dataset_path));
  if (options.epochs > 0) in.config.mutable_love()->set_epochs(options.epochs);
  VTE_RETURN_IF_ERROR(InFile(config_path, ValidateLoveStage(in.config)));
  LoveRunOptions run;
  run.out_dir = options.out_dir;
  run.resume = options.resume;
  run.stop_after_steps = options.stop_after;
  run.progress = options.progress;
  run.dataset_path = dataset_path;
  VTE_ASSIGN_OR_RETURN(
      std::unique_ptr<ProcessGroup> group,
      JoinRun(options.distributed, &in.config, {dataset_path}));
  run.group = group.get();
  return TrainLove(in.data, in.config, run);
}

absl::Status RunVteStage(const std::string& config_path,
                         const std::string& dataset_path,
                         const std::string& love_path,
                         const StageOptions& options) {
  VTE_ASSIGN_OR_RETURN(StageInputs loaded,
                       LoadInputs(config_path, dataset_path));
  VteTrainingInputs in;
  in.config = loaded.config;
  if (!in.config.has_vte()) {
    return absl::InvalidArgumentError(
        absl::StrCat(config_path, ": PipelineConfig.vte is missing"));
  }
  const bool mlp = love_path.empty();
  VteConfig& vc = *in.config.mutable_vte();
  vc.set_input(mlp ? VteConfig::OBS_ACTION_MLP : VteConfig::SKILL_LOGITS);
  if (options.epochs > 0) vc.set_epochs(options.epochs);
  VTE_RETURN_IF_ERROR(InFile(config_path, ValidateVteConfig(vc)));
  in.dataset = &loaded.data;
  in.dataset_path = dataset_path;
  in.dims = {loaded.data.attrs.obs_dim, loaded.data.attrs.act_dim, 0};
  if (mlp) {
    in.features =
        [](const TrajectoryBatch& b) -> absl::StatusOr<torch::Tensor> {
      return ObsActionFeatures(b);
    };
  } else {
    VTE_RETURN_IF_ERROR(
        UseFrozenLove(love_path, config_path, dataset_path, &in));
  }
  VTE_ASSIGN_OR_RETURN(
      std::unique_ptr<ProcessGroup> group,
      JoinRun(options.distributed, &in.config, {dataset_path}));
  VteRunOptions run = EpochRunOptions<VteRunOptions>(options);
  run.group = group.get();
  return TrainVte(in, run);
}

absl::Status RunGcpcStage(const std::string& env_id,
                          const std::string& config_path,
                          const std::string& dataset_path, bool use_return,
                          const StageOptions& options) {
  GcpcTrainingInputs in;
  VTE_ASSIGN_OR_RETURN(in.config,
                       ReadTextProto<vte::v1::GcpcRunConfig>(config_path));
  auto config_env = DatasetTaskId(in.config.env());
  if (!config_env.ok() || *config_env != env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(config_path, ": GcpcRunConfig.env \"", in.config.env(),
                     "\" is not ", env_id));
  }
  auto* gc = in.config.mutable_gcpc();
  gc->set_use_return(use_return);
  if (options.epochs > 0) gc->set_epochs(options.epochs);
  VTE_RETURN_IF_ERROR(InFile(config_path, ValidateGcpcConfig(*gc)));
  VTE_ASSIGN_OR_RETURN(TrajectoryDataset data, ReadDataset(dataset_path));
  if (data.attrs.env_id != env_id) {
    return absl::InvalidArgumentError(absl::StrCat(
        dataset_path, " is for ", data.attrs.env_id, ", not ", env_id));
  }
  in.dataset = &data;
  in.dataset_path = dataset_path;
  VTE_ASSIGN_OR_RETURN(
      std::unique_ptr<ProcessGroup> group,
      JoinRun(options.distributed, &in.config, {dataset_path}));
  GcpcRunOptions run = EpochRunOptions<GcpcRunOptions>(options);
  run.group = group.get();
  return TrainGcpc(in, run);
}

absl::StatusOr<HeadsStageReport> RunHeadsStage(
    const std::string& config_path, const std::string& dataset_path,
    const std::string& encoder_dir, bool skill_pooling,
    const std::string& out_dir, const DistributedOptions& distributed) {
  VTE_ASSIGN_OR_RETURN(StageInputs in, LoadInputs(config_path, dataset_path));
  VTE_RETURN_IF_ERROR(
      InFile(config_path, ValidateHeadsConfig(in.config.heads())));
  const std::string table_path =
      encoder_dir + (skill_pooling ? "/skill_pooling.csv" : "/embeddings.csv");
  VTE_ASSIGN_OR_RETURN(EmbeddingTable table, ReadEmbeddingTable(table_path));
  if (!EmbeddingTableDescribes(table, in.data)) {
    return absl::InvalidArgumentError(
        absl::StrCat(table_path, " does not describe ", dataset_path));
  }
  VTE_ASSIGN_OR_RETURN(
      ModelManifest run_manifest,
      ReadTextProto<ModelManifest>(encoder_dir + "/model.pbtxt"));
  const auto kind =
      skill_pooling ? ModelManifest::SKILL_POOLING : run_manifest.encoder();
  const char* encoder_title = "VTE";
  for (const PipelineEncoder& e : kEncoders)
    if (e.kind == kind) encoder_title = e.title;
  HeadsStageReport out;
  out.title = absl::StrCat(in.data.attrs.env_id, " ", encoder_title);
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<ProcessGroup> group,
                       JoinRun(distributed, &in.config.heads(), {table_path}));
  VTE_ASSIGN_OR_RETURN(
      out.report, RunHeads(table, in.data.attrs.level_names, in.config.heads(),
                           out_dir, out.title, group.get()));
  if (group != nullptr && !group->is_root()) return out;
  // the summary names what was embedded
  const std::string summary_path = out_dir + "/heads.pbtxt";
  if (auto summary = ReadTextProto<ModelManifest>(summary_path); summary.ok()) {
    summary->set_name(run_manifest.name());
    summary->set_env_id(in.data.attrs.env_id);
    summary->set_encoder(kind);
    VTE_RETURN_IF_ERROR(WriteTextProto(summary_path, *summary));
  }
  return out;
}

}  // namespace vte
