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
#include "vte/bundle/bundle_policy.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/eval/perturbation_study.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/rl/conditioning_table.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"

namespace vte::trainer {
namespace {

constexpr uint64_t kPerturbationSeedBase = 4'000'000'000ULL;

int Fail(const absl::Status& s, int code) {
  std::cerr << "vte-trainer perturbation-study: " << s.message() << "\n";
  return code;
}

// Change of one metric against the level's unshifted cell, by dimension;
// a series per (level, shift).
std::string ChangePlot(const PerturbationResult& r,
                       const std::vector<std::string>& levels,
                       const std::vector<double>& shifts, int metric,
                       const ChartOptions& opt) {
  auto value = [metric](const PerturbationCell& c) {
    return metric == 0   ? c.return_mean
           : metric == 1 ? c.speed_mean
                         : c.pitch_mean;
  };
  std::vector<Series> series;
  for (int l = 0; l < r.levels; ++l) {
    const PerturbationCell* base = r.Find(l, -1, 0);
    for (double s : shifts) {
      Series line;
      line.name = absl::StrFormat("%s %+g sd", levels[l], s);
      for (int d = 0; d < r.dims; ++d) {
        const PerturbationCell* c = r.Find(l, d, s);
        line.x.push_back(d);
        line.y.push_back(c && base ? value(*c) - value(*base) : 0.0);
      }
      series.push_back(std::move(line));
    }
  }
  return LinePlotSvg(series, opt);
}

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
  if (int rc = ParseCommandFlags("vte-trainer perturbation-study",
                                 "--bundle DIR --dataset FILE --out DIR", args,
                                 flags);
      rc >= 0) {
    return rc;
  }
  if (bundle_dir.empty() || dataset_path.empty() || out_dir.empty()) {
    std::cerr << "vte-trainer perturbation-study: --bundle, --dataset and "
                 "--out are required\n";
    return 2;
  }
  if (episodes <= 0 || !(shift > 0)) {
    std::cerr << "vte-trainer perturbation-study: --episodes and --shift "
                 "must be positive\n";
    return 2;
  }
  SetComputeThreads(1);
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail(data.status(), 2);
  auto loaded = LoadBundle(bundle_dir);
  if (!loaded.ok()) return Fail(loaded.status(), 2);
  const Bundle& bundle = **loaded;
  const auto& m = bundle.manifest();
  if (m.env_id() != data->attrs.env_id) {
    return Fail(absl::InvalidArgumentError(absl::StrCat(
                    bundle_dir, " is a model of ", m.env_id(), ", ",
                    dataset_path, " a dataset of ", data->attrs.env_id)),
                2);
  }
  const int dim = m.embedding_dim();
  if (m.embedding_stats().std_size() != dim) {
    return Fail(absl::FailedPreconditionError(
                    absl::StrCat(bundle_dir,
                                 ": the manifest has no embedding_stats to "
                                 "scale the shifts by")),
                2);
  }
  const std::vector<int> demo_eps = DemonstrationEpisodes(*data);
  const int levels = static_cast<int>(data->attrs.level_names.size());
  auto raw = EmbedDataset(bundle, *data, /*batch_size=*/16);
  if (!raw.ok()) return Fail(raw.status(), 1);
  std::vector<std::vector<float>> base(levels, std::vector<float>(dim, 0.0f));
  std::vector<int> count(levels, 0);
  for (int e : demo_eps) {
    const int l = data->episodes[e].level;
    if (l < 0 || l >= levels) continue;
    for (int d = 0; d < dim; ++d)
      base[l][d] += raw->mu[static_cast<size_t>(e) * dim + d];
    ++count[l];
  }
  for (int l = 0; l < levels; ++l) {
    if (count[l] == 0) {
      return Fail(absl::InvalidArgumentError(absl::StrCat(
                      dataset_path, " has no held-out demonstration of level ",
                      data->attrs.level_names[l])),
                  2);
    }
    for (float& v : base[l]) v /= count[l];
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
  if (!result.ok()) return Fail(result.status(), 1);
  if (!act_error.ok()) return Fail(act_error, 1);

  if (auto s = MakeDirectories(out_dir); !s.ok()) return Fail(s, 1);
  if (auto s = WritePerturbationCsv(out_dir + "/perturbation.csv", *result);
      !s.ok())
    return Fail(s, 1);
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
    return Fail(s, 1);
  const char* names[] = {"return", "speed", "pitch"};
  const char* labels[] = {"change in return", "change in forward speed (m/s)",
                          "change in torso pitch (rad)"};
  for (int metric = 0; metric < 3; ++metric) {
    ChartOptions opt;
    opt.title = absl::StrFormat("%s: %s when one embedding dimension moves",
                                m.env_id(), labels[metric]);
    opt.x_label = "embedding dimension";
    opt.y_label = labels[metric];
    opt.h_lines = {{0.0, ""}};
    const std::string path =
        absl::StrCat(out_dir, "/perturbation_", names[metric], ".svg");
    if (auto s = WriteSvg(path, ChangePlot(*result, data->attrs.level_names,
                                           options.shifts, metric, opt));
        !s.ok())
      return Fail(s, 1);
  }
  std::cout << md;
  return 0;
}

}  // namespace vte::trainer
