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
#include "vte/bundle/bundle_policy.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/eval/perturbation_study.h"
#include "vte/nn/compute_threads.h"
#include "vte/report/perturbation_report.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"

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
  auto loaded = LoadBundle(bundle_dir);
  if (!loaded.ok()) return Fail(kCommand, loaded.status(), kExitBadInput);
  const Bundle& bundle = **loaded;
  const auto& m = bundle.manifest();
  if (m.env_id() != data->attrs.env_id) {
    return Fail(kCommand,
                absl::InvalidArgumentError(absl::StrCat(
                    bundle_dir, " is a model of ", m.env_id(), ", ",
                    dataset_path, " a dataset of ", data->attrs.env_id)));
  }
  const int dim = m.embedding_dim();
  if (m.embedding_stats().std_size() != dim) {
    return Fail(kCommand,
                absl::FailedPreconditionError(
                    absl::StrCat(bundle_dir,
                                 ": the manifest has no embedding_stats to "
                                 "scale the shifts by")),
                kExitBadInput);
  }
  const int levels = static_cast<int>(data->attrs.level_names.size());
  auto raw = EmbedDataset(bundle, *data, /*batch_size=*/16);
  if (!raw.ok()) return Fail(kCommand, raw.status(), kExitFailed);
  const std::vector<std::vector<float>> base =
      DemonstrationMeanEmbeddings(*data, *raw);
  for (int l = 0; l < levels; ++l) {
    if (base[l].empty()) {
      return Fail(kCommand,
                  absl::InvalidArgumentError(absl::StrCat(
                      dataset_path, " has no held-out demonstration of level ",
                      data->attrs.level_names[l])));
    }
  }
  const std::vector<float> dim_std(m.embedding_stats().std().begin(),
                                   m.embedding_stats().std().end());

  PerturbationOptions options;
  options.shifts = {-shift, shift};
  options.episodes = episodes;
  options.base_seed = kPerturbationSeedBase + static_cast<uint64_t>(seed);
  absl::Status act_error;
  std::fprintf(stderr,
               "%d levels x (1 + %d dims x 2 shifts) x %d episodes of %s/%lld "
               "(%s)...\n",
               levels, dim, episodes, m.name().c_str(),
               static_cast<long long>(m.version()),
               vte::v1::ModelManifest::ActPolicy_Name(m.act_policy()).c_str());
  auto result = RunPerturbationStudy(data->attrs.env_id, base, dim_std, options,
                                     BundleActPolicy(bundle, &act_error));
  if (!result.ok()) return Fail(kCommand, result.status(), kExitFailed);
  if (!act_error.ok()) return Fail(kCommand, act_error, kExitFailed);

  if (auto s = MakeDirectories(out_dir); !s.ok())
    return Fail(kCommand, s, kExitFailed);
  if (auto s = WritePerturbationCsv(out_dir + "/perturbation.csv", *result);
      !s.ok())
    return Fail(kCommand, s, kExitFailed);
  const std::string heading =
      title.empty()
          ? absl::StrFormat(
                "%s: %s/%lld, %s, one dimension shifted by "
                "+-%g sd, %d episodes per cell",
                m.env_id(), m.name(), static_cast<long long>(m.version()),
                vte::v1::ModelManifest::ActPolicy_Name(m.act_policy()), shift,
                episodes)
          : title;
  const std::string md =
      PerturbationMarkdown(*result, data->attrs.level_names, heading);
  if (auto s = WriteFileAtomically(out_dir + "/perturbation.md", md); !s.ok())
    return Fail(kCommand, s, kExitFailed);
  if (auto s = WritePerturbationPlots(out_dir, m.env_id(), *result,
                                      data->attrs.level_names, options.shifts);
      !s.ok())
    return Fail(kCommand, s, kExitFailed);
  std::cout << md;
  return 0;
}

}  // namespace vte::trainer
