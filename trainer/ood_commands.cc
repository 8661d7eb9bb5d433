// vte-trainer ood-eval: measures (and, with --calibrate, calibrates) a
// bundle's out-of-distribution score on the OOD sets of vte/eval/ood_sets.h
// and writes the report of vte/report/ood_report.h
// (docs/search_ood_streaming.md).
#include <iostream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/bundle/export/search_index_export.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/eval/ood_evaluation.h"
#include "vte/eval/ood_sets.h"
#include "vte/nn/compute_threads.h"
#include "vte/report/ood_report.h"
#include "vte/serving/servable.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/cli.h"

namespace vte::trainer {

namespace {

constexpr char kCommand[] = "ood-eval";

struct OodEvalInputs {
  std::string bundle_dir, dataset, out;
  OodSetOptions sets;
  int batch = 32;
  bool calibrate = false;
};

int RunOodEval(const OodEvalInputs& in) {
  SetComputeThreads(1);
  auto bundle = LoadBundle(in.bundle_dir);
  if (!bundle.ok()) return Fail(kCommand, bundle.status(), kExitBadInput);
  auto ds = ReadDataset(in.dataset);
  if (!ds.ok()) return Fail(kCommand, ds.status(), kExitBadInput);
  const auto& m = (*bundle)->manifest();
  // every policy file is read before the first episode runs
  auto sources = LoadOodSetSources(m, in.sets);
  if (!sources.ok()) return Fail(kCommand, sources.status(), kExitBadInput);
  auto sets = RollOutOodSets(m.env_id(), std::move(*sources), ds->attrs);
  if (!sets.ok()) return Fail(kCommand, sets.status(), kExitFailed);
  auto emb = EmbedDataset(**bundle, *ds, in.batch);
  if (!emb.ok()) return Fail(kCommand, emb.status(), kExitFailed);
  auto ev = EvaluateOod(**bundle, *ds, *emb, *sets, in.batch);
  if (!ev.ok()) return Fail(kCommand, ev.status(), kExitFailed);
  auto calibration = CalibrationFor(*ev, ev->best);
  if (!calibration.ok()) {
    return Fail(kCommand, calibration.status(), kExitFailed);
  }
  auto md = WriteOodReport(in.out, m, *sets, *ev, *calibration);
  if (!md.ok()) return Fail(kCommand, md.status(), kExitFailed);
  std::cout << *md;
  if (in.calibrate) {
    auto published = SetOodCalibration(in.bundle_dir, *calibration);
    if (!published.ok()) return Fail(kCommand, published.status(), kExitFailed);
    absl::PrintF("published %s with manifest.ood (%s)\n", published->dir,
                 OodScoreTitle(ev->candidates[ev->best].score));
  }
  return 0;
}

}  // namespace

int OodEval(const Args& args) {
  OodEvalInputs in;
  OodSetOptions& o = in.sets;
  int64_t seed = 0;
  FlagSet flags;
  flags.String("bundle", &in.bundle_dir, "the bundle version folder");
  flags.String("dataset", &in.dataset, "its training dataset (.h5)");
  flags.String("out", &in.out,
               "folder for ood.md, ood_scores.csv and ood_<score>.svg");
  flags.Int("episodes", &o.episodes,
            "episodes of each out-of-distribution set");
  flags.Int("seed", &seed, "reset seed of the first episode of each set");
  flags.String(
      "sac_actor", &o.sac_actor,
      absl::StrCat("a SAC actor between or beyond the training "
                   "levels (e.g. ",
                   kSacMilestonesDir, "/hopper/actors/actor-0000185000.pt)"));
  flags.Int("sac_hidden_layers", &o.sac_hidden_layers, "its hidden layers");
  flags.Int("sac_hidden_width", &o.sac_hidden_width, "its hidden width");
  flags.String("policies", &o.level_policies,
               absl::StrCat("the level policies (", kLevelPoliciesDir,
                            "/<env>), rolled out in the perturbed "
                            "environment"));
  flags.Double("mass_scale", &o.mass_scale,
               "body mass (and inertia) factor of the perturbed environment");
  flags.Int("batch", &in.batch, "trajectories per Embed call");
  flags.Bool("calibrate", &in.calibrate,
             "write the best score's calibration into the bundle's manifest "
             "(manifest.ood)");
  flags.Require("bundle", "dataset", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer ood-eval",
          "--bundle DIR --dataset FILE --out DIR [--sac_actor FILE] "
          "[--policies DIR]",
          args, flags);
      rc >= 0) {
    return rc;
  }
  if (o.episodes <= 0) {
    return Fail(kCommand,
                absl::InvalidArgumentError("--episodes must be positive"));
  }
  o.seed = static_cast<uint64_t>(seed);
  return RunOodEval(in);
}

}  // namespace vte::trainer
