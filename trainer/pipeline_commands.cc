// vte-trainer pipeline: love -> vte -> heads on one environment's dataset,
// then the bundle export (models/<name>/<version>/). With --baseline gcpc or
// gcpc-nr: gcpc -> heads -> export (the heads config is still the
// PipelineConfig's, so every encoder gets the same heads); a baseline's
// bundle goes to artifacts/baselines/<name>/<version>/, since the model
// repository holds only what it serves.
//
// Each stage is a call of vte/models/pipeline_stages.h, the one the stage's
// own subcommand makes, chosen by the encoder (PipelineEncoder), so the
// pipeline and the single-stage commands cannot drift apart. A stage that
// finished in an earlier invocation (recorded in <runs>/pipeline.pbtxt with its
// wall time) is skipped; an unfinished one resumes from its checkpoints.
// Re-running after a kill continues the work.
#include <algorithm>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "trainer/stage_summaries.h"
#include "vte/bundle/export/bundle_export.h"
#include "vte/bundle/export/pipeline_bundle.h"
#include "vte/env/tasks.h"
#include "vte/models/pipeline_stages.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/cli.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/util/version_folders.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte::trainer {
namespace {

namespace fs = std::filesystem;
using vte::v1::ProvenanceInfo;

constexpr char kCommand[] = "pipeline";

struct Stage {
  std::string name;  // key in pipeline.pbtxt, also the run sub-folder
  std::string what;  // one line for the log: the stage's inputs and output
  std::function<absl::Status()> run;
};

// Where a pipeline run reads and writes.
struct PipelinePaths {
  std::string env_id, config, gcpc_config, dataset;
  std::string love_dir, encoder_dir, heads_dir;
};

// The stages `encoder` needs, in order: LOVE (VTE, skill pooling), the
// encoder (VTE, VTE-MLP, GCPC or GCPC-NR; skill pooling reuses VTE's), the
// heads. Each resumes from its checkpoints and records `command_line`.
std::vector<Stage> StagesFor(const PipelineEncoder& encoder,
                             const PipelinePaths& p,
                             const std::string& command_line) {
  auto in = [command_line](const std::string& dir) {
    StageOptions o;
    o.out_dir = dir;
    o.resume = true;
    o.command_line = command_line;
    return o;
  };
  const std::string on = absl::StrCat(p.config, " on ", p.dataset);
  std::vector<Stage> stages;
  if (encoder.trains_love) {
    stages.push_back({"love", absl::StrCat(on, " -> ", p.love_dir), [=] {
                        auto r =
                            RunLoveStage(p.config, p.dataset, in(p.love_dir));
                        if (r.ok()) PrintLoveSummary(*r);
                        return r.status();
                      }});
  }
  if (encoder.gcpc) {
    const bool use_return = encoder.kind == vte::v1::ModelManifest::GCPC;
    stages.push_back(
        {encoder.encoder_stage,
         absl::StrCat(p.gcpc_config, " on ", p.dataset, " -> ", p.encoder_dir),
         [=] {
           return RunGcpcStage(p.env_id, p.gcpc_config, p.dataset, use_return,
                               in(p.encoder_dir));
         }});
  } else {
    // VTE on the LOVE run's skill logits, or VTE-MLP on (x, a)
    const std::string love =
        encoder.trains_love ? p.love_dir + "/love.pt" : std::string();
    stages.push_back({encoder.encoder_stage,
                      absl::StrCat(on, love.empty() ? "" : " + " + love, " -> ",
                                   p.encoder_dir),
                      [=] {
                        return RunVteStage(p.config, p.dataset, love,
                                           in(p.encoder_dir));
                      }});
  }
  const bool pooled = encoder.kind == vte::v1::ModelManifest::SKILL_POOLING;
  stages.push_back(
      {encoder.heads_stage,
       absl::StrCat(p.encoder_dir, pooled ? " (skill pooling)" : "", " -> ",
                    p.heads_dir),
       [=] {
         auto r = RunHeadsStage(p.config, p.dataset, p.encoder_dir, pooled,
                                p.heads_dir);
         if (r.ok()) PrintHeadsSummary(*r);
         return r.status();
       }});
  return stages;
}

// A stage's training time over all the invocations that ran it: the last
// wall_seconds of its train.csv (the training loops carry it across resumes),
// or this invocation's time when the stage keeps no such log (heads).
double StageSeconds(const std::string& stage_dir, double this_invocation) {
  auto log = CsvWriter::Read(stage_dir + "/train.csv");
  if (!log.ok() || log->rows.empty() || log->Column("wall_seconds") < 0)
    return this_invocation;
  return std::max(this_invocation,
                  log->rows.back()[log->Column("wall_seconds")]);
}

// Runs the stages not yet recorded as finished in state_path, recording each
// as it finishes. Returns the exit code of the first failing stage.
int RunStages(const std::vector<Stage>& stages, const std::string& state_path,
              const std::string& dataset_path) {
  ProvenanceInfo state;
  if (fs::exists(state_path)) {
    auto s = ReadTextProto<ProvenanceInfo>(state_path);
    if (!s.ok()) return Fail(kCommand, s.status(), kExitBadInput);
    state = *s;
  }
  // finished stages are reused only for the dataset they were trained on: a
  // regenerated dataset under the same path needs a new --runs folder
  uint64_t digest = 0;
  if (auto d = FileFnv1a64(dataset_path); d.ok()) {
    digest = *d;
  } else {
    return Fail(kCommand, Prefixed("--dataset: ", d.status()), kExitBadInput);
  }
  if (state.dataset_fnv1a64() != 0 && state.dataset_fnv1a64() != digest) {
    return Fail(
        kCommand,
        absl::InvalidArgumentError(absl::StrFormat(
            "%s was trained on another dataset (%s, fnv1a64 %016x); "
            "%s is %016x. Use a new --runs folder.",
            fs::path(state_path).parent_path().string(), state.dataset_path(),
            state.dataset_fnv1a64(), dataset_path, digest)));
  }
  if (state.dataset_fnv1a64() == 0) {
    state.set_dataset_path(dataset_path);
    state.set_dataset_fnv1a64(digest);
    if (auto s = WriteTextProto(state_path, state); !s.ok())
      return Fail(kCommand, s, kExitFailed);
  }
  for (const Stage& stage : stages) {
    if (state.stage_seconds().contains(stage.name)) {
      std::cerr << absl::StrFormat(
          "pipeline: %s finished earlier (%.0f s), skipped\n", stage.name,
          state.stage_seconds().at(stage.name));
      continue;
    }
    std::cerr << "pipeline: " << stage.name << ": " << stage.what << "\n";
    const absl::Time start = absl::Now();
    if (absl::Status s = stage.run(); !s.ok()) {
      return Fail(kCommand,
                  Prefixed(absl::StrCat("stage ", stage.name, ": "), s));
    }
    const double seconds =
        StageSeconds((fs::path(state_path).parent_path() / stage.name).string(),
                     absl::ToDoubleSeconds(absl::Now() - start));
    (*state.mutable_stage_seconds())[stage.name] = seconds;
    // another pipeline (a baseline run beside this one) may have finished
    // stages in the same runs folder meanwhile: keep what it recorded
    if (auto now = ReadTextProto<ProvenanceInfo>(state_path); now.ok()) {
      for (const auto& [name, sec] : now->stage_seconds())
        state.mutable_stage_seconds()->insert({name, sec});
    }
    if (auto s = WriteTextProto(state_path, state); !s.ok())
      return Fail(kCommand, s, kExitFailed);
  }
  return 0;
}

// Exports the finished stages' bundle as root/name/<version> (0: the next
// one, unless these weights were exported earlier), with each stage's
// training time from state_path.
int ExportStages(const std::vector<Stage>& stages,
                 const std::string& state_path, BundleParts parts,
                 const std::string& root, const std::string& name,
                 int64_t version) {
  auto state = ReadTextProto<ProvenanceInfo>(state_path);
  if (state.ok()) {
    for (const Stage& s : stages)
      parts.stage_seconds[s.name] = state->stage_seconds().at(s.name);
  }
  if (version == 0) {
    if (const std::string dir = FindExportedVersion(parts, root, name);
        !dir.empty()) {
      std::cout << "these weights were exported earlier as " << dir
                << "; nothing to do\n";
      return 0;
    }
  }
  auto v = ExportBundle(parts, root, name, version);
  if (!v.ok())
    return Fail(kCommand, Prefixed("export: ", v.status()), kExitFailed);
  const auto& metrics = parts.manifest.metrics();
  std::cout << absl::StrFormat(
      "exported %s/%s/%d: test accuracy %.2f%%, return relative error "
      "%.2f%%\n",
      root, name, *v,
      100 * (metrics.contains("accuracy") ? metrics.at("accuracy") : 0.0),
      100 * (metrics.contains("regression_rel_error")
                 ? metrics.at("regression_rel_error")
                 : 0.0));
  return 0;
}

}  // namespace

int Pipeline(const Args& args) {
  std::string env, config_path, gcpc_config_path, dataset_path, runs,
      models_root = kModelRepositoryDir, baselines_root = kBaselinesDir, name,
      baseline;
  int64_t version = 0;
  FlagSet flags;
  flags.String("env", &env,
               "Hopper-v4, Walker2d-v4, HalfCheetah-v4 (or alias)");
  flags.String("config", &config_path,
               "PipelineConfig; empty: configs/pipeline_<env>.pbtxt");
  flags.String("gcpc_config", &gcpc_config_path,
               "GcpcRunConfig for --baseline gcpc|gcpc-nr; empty: "
               "configs/gcpc_<env>.pbtxt");
  flags.String("dataset", &dataset_path,
               "trajectory dataset; empty: data/<env>.h5");
  flags.String("runs", &runs,
               "folder of the stage runs; empty: "
               "$VTE_RUNS/pipeline_<env> (default ~/vte-runs/...)");
  flags.String("models", &models_root,
               "model repository root the VTE bundle is exported into");
  flags.String("baselines", &baselines_root,
               "root a --baseline bundle is exported into");
  flags.String("name", &name,
               "model name; empty: <env>, <env>-vte-mlp, <env>-skill-pooling, "
               "<env>-gcpc or <env>-gcpc-nr");
  flags.Int("version", &version,
            "bundle version to write (0: one more than the newest)");
  flags.String("baseline", &baseline,
               "\"vte-mlp\", \"skill-pooling\", \"gcpc\" or \"gcpc-nr\" "
               "instead of VTE");
  if (int rc = ParseCommandFlags(
          "vte-trainer pipeline",
          "--env ENV [--config FILE] [--dataset FILE] [--runs DIR] "
          "[--models DIR] [--baselines DIR] "
          "[--baseline vte-mlp|skill-pooling|gcpc|gcpc-nr]",
          args, flags);
      rc >= 0) {
    return rc;
  }
  auto env_id = DatasetTaskId(env);
  if (!env_id.ok()) {
    return Fail(kCommand, Prefixed("--env ", env_id.status()), kExitBadInput);
  }
  auto encoder = PipelineEncoderFromFlag(baseline);
  if (!encoder.ok()) return Fail(kCommand, encoder.status());
  const std::string env_name = ShortEnvName(*env_id);
  if (config_path.empty())
    config_path = absl::StrCat("configs/pipeline_", env_name, ".pbtxt");
  if (gcpc_config_path.empty())
    gcpc_config_path = absl::StrCat("configs/gcpc_", env_name, ".pbtxt");
  if (dataset_path.empty())
    dataset_path = absl::StrCat("data/", env_name, ".h5");
  if (runs.empty())
    runs = absl::StrCat(DefaultRunsDir(), "/pipeline_", env_name);
  if (name.empty())
    name = baseline.empty() ? env_name : absl::StrCat(env_name, "-", baseline);
  const std::string love_dir = runs + "/love";
  const std::string vte_dir = runs + "/" + encoder->encoder_stage;
  const std::string heads_dir = runs + "/" + encoder->heads_stage;
  std::error_code ec;
  fs::create_directories(runs, ec);

  PipelinePaths paths{*env_id,  config_path, gcpc_config_path, dataset_path,
                      love_dir, vte_dir,     heads_dir};
  const std::vector<Stage> stages = StagesFor(
      *encoder, paths,
      absl::StrCat("vte-trainer pipeline ", absl::StrJoin(args, " ")));
  const bool skill_pooling =
      encoder->kind == vte::v1::ModelManifest::SKILL_POOLING;
  const std::string state_path = runs + "/pipeline.pbtxt";
  if (int rc = RunStages(stages, state_path, dataset_path); rc != 0) return rc;

  auto parts = PipelineBundleParts(vte_dir, heads_dir, love_dir, skill_pooling);
  if (!parts.ok()) return Fail(kCommand, parts.status(), kExitFailed);
  parts->command_line =
      absl::StrCat("vte-trainer pipeline ", absl::StrJoin(args, " "));
  return ExportStages(stages, state_path, *std::move(parts),
                      baseline.empty() ? models_root : baselines_root, name,
                      version);
}

}  // namespace vte::trainer
