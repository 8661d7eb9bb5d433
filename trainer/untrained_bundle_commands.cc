// vte-trainer untrained-bundle: a freshly initialised (untrained) model
// bundle that vte-server loads like a trained one
// (vte/bundle/export/untrained_bundle_export.h): with --config, a pipeline
// config's architecture at its real sizes; with --env, a tiny VTE-MLP.
//   vte-trainer untrained-bundle --env hopper --out DIR [--name hopper]
//                                [--version 1]
//   vte-trainer untrained-bundle --config configs/pipeline_hopper.pbtxt
//                                --out DIR
#include <iostream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/bundle/export/untrained_bundle_export.h"
#include "vte/env/tasks.h"
#include "vte/util/cli.h"
#include "vte/util/proto_text.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte::trainer {

int UntrainedBundle(const Args& args) {
  constexpr char kCommand[] = "untrained-bundle";
  std::string env, config;
  UntrainedBundleOptions o;
  int64_t version = 0, seed = 1;
  FlagSet flags;
  flags.String("env", &env, "environment id or alias (tiny bundle)");
  flags.String("config", &config,
               "pipeline config: its architecture at full size instead");
  flags.String("out", &o.models_root, "model repository root (required)");
  flags.String("name", &o.name, "model name (default: the env's short name)");
  flags.Int("version", &version, "version folder (0 = next free)");
  flags.Int("seed", &seed, "torch seed of the initial weights");
  flags.Require("out");
  flags.RequireOneOf("env", "config");
  if (int rc = ParseCommandFlags(
          "vte-trainer untrained-bundle",
          "(--env <env> | --config <pipeline.pbtxt>) --out <dir>", args, flags);
      rc >= 0) {
    return rc;
  }
  vte::v1::PipelineConfig pipeline;
  if (!config.empty()) {
    auto read = ReadTextProto<vte::v1::PipelineConfig>(config);
    if (!read.ok()) return Fail(kCommand, read.status(), kExitFailed);
    pipeline = *read;
  } else {
    pipeline = TinyUntrainedPipeline(env);
  }
  auto id = CanonicalEnvId(pipeline.env());
  if (!id.ok()) return Fail(kCommand, id.status(), kExitBadInput);
  if (o.name.empty()) {
    o.name = absl::AsciiStrToLower(id->substr(0, id->find('-')));
  }
  o.version = version;
  o.seed = static_cast<uint64_t>(seed);
  o.command_line = "vte-trainer untrained-bundle";
  for (const std::string& a : args) absl::StrAppend(&o.command_line, " ", a);
  auto v = ExportUntrainedBundle(pipeline, o);
  if (!v.ok()) return Fail(kCommand, v.status(), kExitFailed);
  std::cout << o.models_root << "/" << o.name << "/" << *v << "\n";
  return 0;
}

}  // namespace vte::trainer
