// vte-trainer index and ood-eval: the similar-trajectory search index of a
// bundle and the measurement (and calibration) of its out-of-distribution
// score (docs/search_ood_streaming.md).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "vte/bundle/export/search_index_export.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/datagen/collection.h"
#include "vte/env/perturbed_env.h"
#include "vte/env/tasks.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/eval/ood_evaluation.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"

namespace vte::trainer {
namespace {

using vte::v1::OodCalibration;

int Fail(const std::string& command, const absl::Status& s, int code = 1) {
  std::cerr << "vte-trainer " << command << ": " << s.message() << "\n";
  return code;
}

std::string ScoreName(OodCalibration::Score s) {
  switch (s) {
    case OodCalibration::MAHALANOBIS:
      return "Mahalanobis distance";
    case OodCalibration::PRIOR_KL:
      return "KL to the prior";
    case OodCalibration::ACTION_NLL:
      return "decoder action NLL";
    default:
      return "?";
  }
}

// Fraction of `scores` above `threshold`.
double Above(const std::vector<float>& scores, double threshold) {
  if (scores.empty()) return 0;
  return static_cast<double>(
             std::count_if(scores.begin(), scores.end(),
                           [&](float s) { return s > threshold; })) /
         scores.size();
}

}  // namespace

int Index(const Args& args) {
  std::string bundle_dir, dataset;
  SearchIndexOptions o;
  int64_t exact_below = o.exact_below;
  FlagSet flags;
  flags.String("bundle", &bundle_dir,
               "the bundle version folder to index; the index is published "
               "as the model's next version (this one is left as it is)");
  flags.String("dataset", &dataset, "the dataset to index (.h5)");
  flags.Int("exact_below", &exact_below,
            "search exactly below this many entries, HNSW at and above (0 = "
            "always exact)");
  flags.Int("hnsw_m", &o.hnsw.m, "HNSW graph degree");
  flags.Int("hnsw_ef_construction", &o.hnsw.ef_construction,
            "HNSW beam width while building");
  flags.Int("hnsw_ef_search", &o.hnsw.ef_search, "HNSW beam width of a query");
  flags.Int("batch", &o.batch_size, "trajectories per Embed call");
  if (int rc = ParseCommandFlags("vte-trainer index",
                                 "--bundle models/<env>/<v> --dataset FILE",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  if (bundle_dir.empty() || dataset.empty()) {
    std::cerr << "vte-trainer index: --bundle and --dataset are required\n";
    return 2;
  }
  o.exact_below = exact_below;
  SetComputeThreads(1);
  auto added = AddSearchIndex(bundle_dir, dataset, o);
  if (!added.ok()) return Fail("index", added.status());
  const vte::v1::SearchIndexInfo& info = added->info;
  const bool exact =
      info.exact_below() <= 0 || info.entries() < info.exact_below();
  absl::PrintF(
      "indexed %d episodes of %s (%s search): published %s with "
      "search_index.bin\n",
      info.entries(), dataset, exact ? "exact" : "hnsw", added->published.dir);
  return 0;
}

int OodEval(const Args& args) {
  std::string bundle_dir, dataset, out, sac_actor, policies;
  int episodes = 30, batch = 32, sac_layers = 2, sac_width = 256;
  int64_t seed = 0;
  double mass_scale = 1.5;
  bool calibrate = false;
  FlagSet flags;
  flags.String("bundle", &bundle_dir, "the bundle version folder");
  flags.String("dataset", &dataset, "its training dataset (.h5)");
  flags.String("out", &out,
               "folder for ood.md, ood_scores.csv and ood_<score>.svg");
  flags.Int("episodes", &episodes, "episodes of each out-of-distribution set");
  flags.Int("seed", &seed, "reset seed of the first episode of each set");
  flags.String("sac_actor", &sac_actor,
               "a SAC actor between or beyond the training levels (e.g. "
               "models/sac_milestones/hopper/actors/actor-0000185000.pt)");
  flags.Int("sac_hidden_layers", &sac_layers, "its hidden layers");
  flags.Int("sac_hidden_width", &sac_width, "its hidden width");
  flags.String(
      "policies", &policies,
      "the level policies (artifacts/level-policies/<env>), rolled out in the "
      "perturbed environment");
  flags.Double("mass_scale", &mass_scale,
               "body mass (and inertia) factor of the perturbed environment");
  flags.Int("batch", &batch, "trajectories per Embed call");
  flags.Bool("calibrate", &calibrate,
             "write the best score's calibration into the bundle's manifest "
             "(manifest.ood)");
  if (int rc = ParseCommandFlags(
          "vte-trainer ood-eval",
          "--bundle DIR --dataset FILE --out DIR [--sac_actor FILE] "
          "[--policies DIR]",
          args, flags);
      rc >= 0) {
    return rc;
  }
  const std::string cmd = "ood-eval";
  if (bundle_dir.empty() || dataset.empty() || out.empty()) {
    std::cerr << "vte-trainer ood-eval: --bundle, --dataset and --out are "
                 "required\n";
    return 2;
  }
  if (episodes <= 0) {
    std::cerr << "vte-trainer ood-eval: --episodes must be positive\n";
    return 2;
  }
  SetComputeThreads(1);
  auto bundle = LoadBundle(bundle_dir);
  if (!bundle.ok()) return Fail(cmd, bundle.status(), 2);
  auto ds = ReadDataset(dataset);
  if (!ds.ok()) return Fail(cmd, ds.status(), 2);
  const auto& m = (*bundle)->manifest();
  const int obs_dim = m.obs_dim(), act_dim = m.act_dim();

  std::vector<OodSet> sets;
  auto env = MakeEnv(m.env_id());
  if (!env.ok()) return Fail(cmd, env.status());
  auto add_set = [&](const std::string& name) -> OodSet& {
    sets.push_back({name, "", TrajectoryDataset()});
    sets.back().episodes.attrs = ds->attrs;
    return sets.back();
  };
  {
    OodSet& s = add_set("random_policy");
    s.description = "uniform random actions";
    if (auto st = AppendRollouts(**env, episodes, seed,
                                 UniformRandomPolicy(act_dim, seed),
                                 "uniform random", &s.episodes);
        !st.ok()) {
      return Fail(cmd, st);
    }
  }
  if (!sac_actor.empty()) {
    auto policy = SacActorPolicy(sac_actor, obs_dim, act_dim, sac_layers,
                                 sac_width, seed + 1);
    if (!policy.ok()) return Fail(cmd, policy.status(), 2);
    OodSet& s = add_set("sac_checkpoint");
    if (auto st = AppendRollouts(**env, episodes, seed, *policy, sac_actor,
                                 &s.episodes);
        !st.ok()) {
      return Fail(cmd, st);
    }
    double mean = 0;
    for (const auto& e : s.episodes.episodes) mean += e.ret / episodes;
    s.description = absl::StrFormat(
        "SAC actor %s (mean return %.0f)",
        std::filesystem::path(sac_actor).filename().string(), mean);
  }
  if (!policies.empty()) {
    auto perturbed = MakePerturbedEnv(m.env_id(), {mass_scale});
    if (!perturbed.ok()) return Fail(cmd, perturbed.status(), 2);
    OodSet& s = add_set("perturbed_mass");
    s.description =
        absl::StrFormat("the level policies with body mass x %g", mass_scale);
    const int per_level = std::max(1, episodes / m.level_names_size());
    for (int l = 0; l < m.level_names_size(); ++l) {
      auto level =
          ReadLevelPolicy(m.level_names(l), policies + "/" + m.level_names(l));
      if (!level.ok()) return Fail(cmd, level.status(), 2);
      auto policy =
          SacActorPolicy(level->dir + "/actor.pt", obs_dim, act_dim,
                         level->manifest.hidden_layers(),
                         level->manifest.hidden_width(), seed + 2 + l);
      if (!policy.ok()) return Fail(cmd, policy.status(), 2);
      if (auto st = AppendRollouts(**perturbed, per_level, seed + 1000 * l,
                                   *policy, level->dir, &s.episodes);
          !st.ok()) {
        return Fail(cmd, st);
      }
    }
  }

  auto emb = EmbedDataset(**bundle, *ds, batch);
  if (!emb.ok()) return Fail(cmd, emb.status());
  auto ev = EvaluateOod(**bundle, *ds, *emb, sets, batch);
  if (!ev.ok()) return Fail(cmd, ev.status());

  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  // the table
  std::string md = absl::StrFormat(
      "AUROC of separating %d held-out in-distribution %s episodes (the "
      "heads' test split and the held-out demonstrations) from each set "
      "(%s version %d; Mahalanobis fit on the heads' train split, %d "
      "episodes; thresholds from its validation split, %d episodes).\n\n",
      ev->in_distribution, m.env_id(), m.name(), m.version(), ev->train,
      ev->calibration);
  std::vector<std::string> header = {"score"};
  for (const OodSet& s : sets) header.push_back(s.name);
  header.push_back("mean");
  absl::StrAppend(&md, "| ", absl::StrJoin(header, " | "), " |\n|");
  for (size_t i = 0; i < header.size(); ++i) absl::StrAppend(&md, "---|");
  absl::StrAppend(&md, "\n");
  for (size_t c = 0; c < ev->candidates.size(); ++c) {
    const OodCandidate& k = ev->candidates[c];
    std::vector<std::string> row = {
        ScoreName(k.score) +
        (static_cast<int>(c) == ev->best ? " (chosen)" : "")};
    for (const OodSet& s : sets)
      row.push_back(absl::StrFormat("%.3f", k.auroc.at(s.name)));
    row.push_back(absl::StrFormat("%.3f", k.mean_auroc));
    absl::StrAppend(&md, "| ", absl::StrJoin(row, " | "), " |\n");
  }
  const OodCandidate& best = ev->candidates[ev->best];
  auto calibration = CalibrationFor(*ev, ev->best);
  if (!calibration.ok()) return Fail(cmd, calibration.status());
  absl::StrAppend(&md, "\nSets: ",
                  absl::StrJoin(sets, "; ",
                                [](std::string* o, const OodSet& s) {
                                  absl::StrAppend(o, "`", s.name,
                                                  "` = ", s.description, " (",
                                                  s.episodes.num_episodes(),
                                                  " episodes)");
                                }),
                  ".\n\n");
  absl::StrAppendFormat(
      &md,
      "Chosen score: %s. Thresholds: p95 %.4g, p99 %.4g. Flagged beyond p95 / "
      "p99: held-out in-distribution %.1f %% / %.1f %%",
      ScoreName(best.score), calibration->threshold_p95(),
      calibration->threshold_p99(),
      100 * Above(best.in_distribution, calibration->threshold_p95()),
      100 * Above(best.in_distribution, calibration->threshold_p99()));
  for (const OodSet& s : sets) {
    absl::StrAppendFormat(&md, "; %s %.1f %% / %.1f %%", s.name,
                          100 * Above(best.out_of_distribution.at(s.name),
                                      calibration->threshold_p95()),
                          100 * Above(best.out_of_distribution.at(s.name),
                                      calibration->threshold_p99()));
  }
  absl::StrAppend(&md, ".\n");

  // per-episode scores and the histograms
  std::string csv = "set,score_kind,score\n";
  for (const OodCandidate& k : ev->candidates) {
    const std::string kind = OodCalibration::Score_Name(k.score);
    std::vector<Series> hist;
    Series in{"held-out in-distribution", {}, {}, {}};
    for (float v : k.in_distribution) {
      absl::StrAppend(&csv, "in_distribution,", kind, ",", v, "\n");
    }
    for (float v : k.calibration) {
      absl::StrAppend(&csv, "calibration,", kind, ",", v, "\n");
    }
    std::vector<std::pair<std::string, const std::vector<float>*>> groups = {
        {in.name, &k.in_distribution}};
    for (const OodSet& s : sets) {
      groups.push_back({s.name, &k.out_of_distribution.at(s.name)});
      for (float v : k.out_of_distribution.at(s.name))
        absl::StrAppend(&csv, s.name, ",", kind, ",", v, "\n");
    }
    bool positive = true;
    for (const auto& g : groups)
      for (float v : *g.second) positive &= v > 0;
    for (const auto& [name, values] : groups) {
      Series s;
      s.name = name;
      for (float v : *values) s.y.push_back(positive ? std::log10(v) : v);
      hist.push_back(std::move(s));
    }
    ChartOptions opt;
    opt.title = absl::StrCat(m.env_id(), ": ", ScoreName(k.score),
                             " of held-out and out-of-distribution episodes");
    opt.x_label = positive ? absl::StrCat("log10 ", ScoreName(k.score))
                           : ScoreName(k.score);
    opt.y_label = "episodes";
    const std::string file =
        absl::StrCat("ood_", absl::AsciiStrToLower(kind), ".svg");
    if (auto s = WriteSvg(out + "/" + file, HistogramSvg(hist, 30, opt));
        !s.ok()) {
      return Fail(cmd, s);
    }
    if (&k == &best) {
      absl::StrAppend(&md, "\n![", ScoreName(k.score), " histogram](", file,
                      ")\n");
    }
  }
  if (auto s = WriteFileAtomically(out + "/ood_scores.csv", csv); !s.ok())
    return Fail(cmd, s);
  if (auto s = WriteFileAtomically(out + "/ood.md", md); !s.ok())
    return Fail(cmd, s);
  std::cout << md;
  if (calibrate) {
    auto published = SetOodCalibration(bundle_dir, *calibration);
    if (!published.ok()) return Fail(cmd, published.status());
    absl::PrintF("published %s with manifest.ood (%s)\n", published->dir,
                 ScoreName(best.score));
  }
  return 0;
}

}  // namespace vte::trainer
