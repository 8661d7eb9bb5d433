// vte-trainer vte: train the VTE encoder (stage 2) on the frozen LOVE
// extractor's skill logits, or the VTE-MLP baseline on (x, a).
// vte-trainer heads: train and evaluate the downstream heads on a VTE run's
// embeddings (or on its skill-pooling baseline embeddings).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "google/protobuf/util/message_differencer.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/models/heads_training.h"
#include "vte/models/love_training.h"
#include "vte/models/vte_training.h"
#include "vte/util/cli.h"
#include "vte/util/proto_text.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte::trainer {
namespace {

using vte::v1::PipelineConfig;
using vte::v1::VteConfig;

// Reads the config and the dataset and checks they belong together.
absl::Status LoadInputs(const std::string& config_path,
                        const std::string& dataset_path, PipelineConfig* config,
                        TrajectoryDataset* data) {
  auto c = ReadTextProto<PipelineConfig>(config_path);
  if (!c.ok()) return c.status();
  *config = *c;
  auto env_id = CanonicalEnvId(config->env());
  if (!env_id.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        config_path, ": PipelineConfig.env ", env_id.status().message()));
  }
  auto d = ReadDataset(dataset_path);
  if (!d.ok()) return d.status();
  *data = std::move(*d);
  if (data->attrs.env_id != *env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(dataset_path, " is for ", data->attrs.env_id, ", ",
                     config_path, " for ", *env_id));
  }
  return absl::OkStatus();
}

// `--love` may name love.pt or the LOVE run folder holding it.
std::string LoveRunDir(const std::string& path) {
  std::filesystem::path p(path);
  return p.extension() == ".pt" ? p.parent_path().string() : path;
}

}  // namespace

int Vte(const Args& args) {
  std::string config_path, dataset_path, love_path, out_dir, baseline;
  bool resume = false, quiet = false;
  int stop_after = -1, epochs = 0;
  FlagSet flags;
  flags.String("config", &config_path,
               "PipelineConfig text proto (configs/pipeline_<env>.pbtxt)");
  flags.String("dataset", &dataset_path, "trajectory dataset (data/<env>.h5)");
  flags.String("love", &love_path,
               "the trained extractor: runs/love_<env>/love.pt or its folder "
               "(not with --baseline vte-mlp)");
  flags.String("out", &out_dir,
               "output folder (vte.pt, model.pbtxt, embeddings, logs, "
               "checkpoints)");
  flags.String("baseline", &baseline,
               "\"vte-mlp\": MLP(x, a) features instead of the skill logits");
  flags.Bool("resume", &resume,
             "continue from the newest complete checkpoint in --out");
  flags.Int("stop_after", &stop_after,
            "stop after this many epochs in this process (-1: run to the end)");
  flags.Int("epochs", &epochs, "override vte.epochs (0: keep)");
  flags.Bool("quiet", &quiet, "no progress line");
  flags.Require("config", "dataset", "out");
  if (int rc = ParseCommandFlags("vte-trainer vte",
                                 "--config FILE --dataset FILE --love "
                                 "FILE --out DIR [--resume] [--baseline "
                                 "vte-mlp]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  const bool mlp = baseline == "vte-mlp";
  if (!baseline.empty() && !mlp) {
    return Fail("vte", absl::InvalidArgumentError(absl::StrCat(
                           "--baseline must be vte-mlp, got ", baseline)));
  }
  if (!mlp && love_path.empty()) {
    return Fail("vte", absl::InvalidArgumentError(
                           "--love is required (without --baseline vte-mlp)"));
  }
  VteTrainingInputs in;
  TrajectoryDataset data;
  if (auto s = LoadInputs(config_path, dataset_path, &in.config, &data);
      !s.ok()) {
    return Fail("vte", s, kExitBadInput);
  }
  if (!in.config.has_vte()) {
    return Fail("vte", absl::InvalidArgumentError(absl::StrCat(
                           config_path, ": PipelineConfig.vte is missing")));
  }
  VteConfig& vc = *in.config.mutable_vte();
  vc.set_input(mlp ? VteConfig::OBS_ACTION_MLP : VteConfig::SKILL_LOGITS);
  if (epochs > 0) vc.set_epochs(epochs);
  if (auto s = ValidateVteConfig(vc); !s.ok())
    return Fail("vte", Prefixed(config_path + ": ", s), kExitBadInput);
  in.dataset = &data;
  in.dataset_path = dataset_path;
  in.dims = {data.attrs.obs_dim, data.attrs.act_dim, 0};

  if (mlp) {
    in.features =
        [](const TrajectoryBatch& b) -> absl::StatusOr<torch::Tensor> {
      return ObsActionFeatures(b);
    };
  } else {
    // the frozen extractor, with the preprocessing and observation
    // statistics it was trained with
    auto love = LoadTrainedLove(LoveRunDir(love_path));
    if (!love.ok()) return Fail("vte", love.status(), kExitBadInput);
    const auto& lm = love->manifest;
    if (lm.obs_dim() != data.attrs.obs_dim ||
        lm.act_dim() != data.attrs.act_dim) {
      return Fail("vte", absl::InvalidArgumentError(
                             absl::StrCat(love_path,
                                          " was trained for other dimensions "
                                          "than ",
                                          dataset_path)));
    }
    if (!google::protobuf::util::MessageDifferencer::Equals(
            lm.preprocessing(), in.config.preprocessing())) {
      return Fail("vte", absl::InvalidArgumentError(
                             absl::StrCat(config_path,
                                          ": preprocessing differs from the "
                                          "one ",
                                          love_path, " was trained with")));
    }
    in.obs_stats = lm.observation_stats();
    *in.config.mutable_love() = lm.love();
    in.dims.num_skills = lm.love().num_skills();
    in.love_path = love_path;
    in.features = FrozenLoveFeatures(love->love);
  }

  VteRunOptions options;
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after_epochs = stop_after;
  options.progress = !quiet;
  options.command_line =
      absl::StrCat("vte-trainer vte ", absl::StrJoin(args, " "));
  if (auto s = TrainVte(in, options); !s.ok())
    return Fail("vte", s, kExitFailed);
  return 0;
}

int Heads(const Args& args) {
  std::string config_path, dataset_path, vte_dir, out_dir, encoder = "vte";
  FlagSet flags;
  flags.String("config", &config_path,
               "PipelineConfig text proto (its heads section is read)");
  flags.String("dataset", &dataset_path,
               "the trajectory dataset the VTE run embedded (level names, "
               "checks)");
  flags.String("vte", &vte_dir,
               "a finished vte-trainer vte (or gcpc) output folder");
  flags.String("out", &out_dir,
               "output folder (classifier.pt, regressor.pt, heads.pbtxt, "
               "logs)");
  flags.String("encoder", &encoder,
               "\"vte\" (posterior means) or \"skill-pooling\" (mean skill "
               "logits, needs a LOVE-fed run)");
  flags.Require("config", "dataset", "vte", "out");
  if (int rc = ParseCommandFlags("vte-trainer heads",
                                 "--config FILE --dataset FILE --vte DIR "
                                 "--out DIR [--encoder skill-pooling]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  if (encoder != "vte" && encoder != "skill-pooling") {
    return Fail("heads", absl::InvalidArgumentError(
                             "--encoder must be vte or skill-pooling"));
  }
  PipelineConfig config;
  TrajectoryDataset data;
  if (auto s = LoadInputs(config_path, dataset_path, &config, &data); !s.ok())
    return Fail("heads", s, kExitBadInput);
  if (auto s = ValidateHeadsConfig(config.heads()); !s.ok())
    return Fail("heads", Prefixed(config_path + ": ", s), kExitBadInput);
  const std::string table_path =
      vte_dir + (encoder == "vte" ? "/embeddings.csv" : "/skill_pooling.csv");
  auto table = ReadEmbeddingTable(table_path);
  if (!table.ok()) return Fail("heads", table.status(), kExitBadInput);
  if (!EmbeddingTableDescribes(*table, data)) {
    return Fail("heads", absl::InvalidArgumentError(absl::StrCat(
                             table_path, " does not describe ", dataset_path)));
  }
  auto run_manifest =
      ReadTextProto<vte::v1::ModelManifest>(vte_dir + "/model.pbtxt");
  if (!run_manifest.ok())
    return Fail("heads", run_manifest.status(), kExitBadInput);
  const auto kind = encoder == "skill-pooling"
                        ? vte::v1::ModelManifest::SKILL_POOLING
                        : run_manifest->encoder();
  const std::string title = absl::StrCat(
      data.attrs.env_id, " ",
      kind == vte::v1::ModelManifest::SKILL_POOLING ? "skill pooling"
      : kind == vte::v1::ModelManifest::VTE_MLP     ? "VTE-MLP"
      : kind == vte::v1::ModelManifest::GCPC        ? "GCPC"
      : kind == vte::v1::ModelManifest::GCPC_NR     ? "GCPC-NR"
                                                    : "VTE");
  auto report =
      RunHeads(*table, data.attrs.level_names, config.heads(), out_dir, title);
  if (!report.ok()) return Fail("heads", report.status(), kExitFailed);
  // the summary names what was embedded
  auto summary =
      ReadTextProto<vte::v1::ModelManifest>(out_dir + "/heads.pbtxt");
  if (summary.ok()) {
    summary->set_name(run_manifest->name());
    summary->set_env_id(data.attrs.env_id);
    summary->set_encoder(kind);
    if (auto s = WriteTextProto(out_dir + "/heads.pbtxt", *summary); !s.ok())
      return Fail("heads", s, kExitFailed);
  }
  std::cout << absl::StrFormat(
      "%s: %d train / %d validation / %d test trajectories\n"
      "  classification accuracy %.2f%% (validation %.2f%%, best epoch %d)\n"
      "  return relative error   %.2f%% (validation %.2f%%, best epoch %d)\n",
      title, report->split.train.size(), report->split.validation.size(),
      report->split.test.size(), 100 * report->accuracy,
      100 * report->classifier.val_metric_at_best,
      report->classifier.best_epoch, 100 * report->regression_rel_error,
      100 * report->regressor.val_metric_at_best, report->regressor.best_epoch);
  std::string means, stds;
  for (size_t d = 0; d < report->spread.std.size(); ++d) {
    absl::StrAppend(&means, d ? " " : "",
                    absl::StrFormat("%.3g", report->spread.mean[d]));
    absl::StrAppend(&stds, d ? " " : "",
                    absl::StrFormat("%.3g", report->spread.std[d]));
  }
  std::cout << "  embedding spread per dimension: mean [" << means << "], std ["
            << stds << "]\n";
  return 0;
}

}  // namespace vte::trainer
