// vte-trainer perturbation-study: what one embedding dimension does to the
// served policy's behaviour. Per level, the conditioning is the mean raw
// embedding of the level's held-out demonstrations; each dimension in turn
// is shifted by -k and +k of its training standard deviation
// (manifest.embedding_stats) and the bundle's Act policy is rolled out on
// the same reset seeds. Writes perturbation.csv, perturbation.md and one
// plot per metric (change against the unshifted conditioning, by
// dimension).
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/eval/perturbation_study.h"
#include "vte/nn/compute_threads.h"
#include "vte/report/perturbation_report.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"

namespace vte::trainer {
namespace {

constexpr uint64_t kPerturbationSeedBase = 4'000'000'000ULL;
constexpr char kCommand[] = "perturbation-study";

}  // namespace

int PerturbationStudy(const Args& args) {
  std::string bundle_dir, dataset_path, out_dir, title;
  int episodes = 5, seed = 0;
  double shift = 2.0;
  FlagSet flags;
  flags.String("bundle", &bundle_dir, "the model version folder");
  flags.String("dataset", &dataset_path,
               "the dataset with the held-out demonstrations (split 1)");
  flags.String("out", &out_dir, "folder for the CSV, markdown and plots");
  flags.Int("episodes", &episodes, "deterministic episodes per cell");
  flags.Double("shift", &shift, "shift, in standard deviations (-k and +k)");
  flags.Int("seed", &seed, "offset of the episodes' reset seeds");
  flags.String("title", &title, "title of the markdown table");
  flags.Require("bundle", "dataset", "out");
  if (int rc = ParseCommandFlags("vte-trainer perturbation-study",
                                 "--bundle DIR --dataset FILE --out DIR", args,
                                 flags);
      rc >= 0) {
    return rc;
  }
  if (episodes <= 0 || !(shift > 0)) {
    return Fail(kCommand, absl::InvalidArgumentError(
                              "--episodes and --shift must be positive"));
  }
  SetComputeThreads(1);
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail(kCommand, data.status(), kExitBadInput);
  auto bundle = LoadBundle(bundle_dir);
  if (!bundle.ok()) return Fail(kCommand, bundle.status(), kExitBadInput);
  const auto& m = (*bundle)->manifest();
  PerturbationOptions options;
  options.shifts = {-shift, shift};
  options.episodes = episodes;
  options.base_seed = kPerturbationSeedBase + static_cast<uint64_t>(seed);
  const std::string policy =
      vte::v1::ModelManifest::ActPolicy_Name(m.act_policy());
  std::fprintf(stderr,
               "%zu levels x (1 + %d dims x 2 shifts) x %d episodes of %s/%lld "
               "(%s)...\n",
               data->attrs.level_names.size(), m.embedding_dim(), episodes,
               m.name().c_str(), static_cast<long long>(m.version()),
               policy.c_str());
  auto result =
      RunBundlePerturbationStudy(**bundle, *data, dataset_path, options);
  if (!result.ok()) return Fail(kCommand, result.status());
  const std::string heading =
      title.empty()
          ? absl::StrFormat(
                "%s: %s/%lld, %s, one dimension shifted by +-%g sd, "
                "%d episodes per cell",
                m.env_id(), m.name(), static_cast<long long>(m.version()),
                policy, shift, episodes)
          : title;
  auto md =
      WritePerturbationReport(out_dir, m.env_id(), *result,
                              data->attrs.level_names, options.shifts, heading);
  if (!md.ok()) return Fail(kCommand, md.status(), kExitFailed);
  std::cout << *md;
  return 0;
}

}  // namespace vte::trainer
