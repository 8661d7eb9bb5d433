#include "vte/eval/perturbation_study.h"

#include <torch/torch.h>

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/bundle/bundle_policy.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

// `episodes` episodes conditioned on `cond`, reset seeds base_seed + j.
absl::StatusOr<PerturbationCell> RunCell(const std::string& env_id,
                                         const std::vector<float>& cond,
                                         const PerturbationOptions& options,
                                         const ConditionalPolicy& policy) {
  const int64_t n = options.episodes;
  const torch::Tensor c =
      torch::tensor(cond).reshape({1, static_cast<int64_t>(cond.size())});
  const torch::Tensor batch = c.expand({n, c.size(1)}).contiguous();
  auto stats =
      RunEpisodes(env_id, options.episodes, options.base_seed,
                  [&](const torch::Tensor& obs) { return policy(obs, batch); });
  if (!stats.ok()) return stats.status();
  PerturbationCell cell;
  cell.return_mean = stats->mean_return();
  cell.return_std = stats->std_return();
  cell.length_mean = stats->mean_length();
  cell.speed_mean = Mean(stats->mean_x_velocity);
  cell.pitch_mean = Mean(stats->mean_torso_pitch);
  return cell;
}

}  // namespace

const PerturbationCell* PerturbationResult::Find(int level, int dim,
                                                 double shift) const {
  for (const auto& c : cells) {
    if (c.level == level && c.dim == dim && (dim < 0 || c.shift == shift))
      return &c;
  }
  return nullptr;
}

std::vector<std::vector<float>> DemonstrationMeanEmbeddings(
    const TrajectoryDataset& ds, const DatasetEmbeddings& raw) {
  const int dim = raw.dim;
  const int levels = static_cast<int>(ds.attrs.level_names.size());
  std::vector<std::vector<float>> base(levels, std::vector<float>(dim, 0.0f));
  std::vector<int> count(levels, 0);
  for (int e : DemonstrationEpisodes(ds)) {
    const int l = ds.episodes[e].level;
    if (l < 0 || l >= levels) continue;
    for (int d = 0; d < dim; ++d)
      base[l][d] += raw.mu[static_cast<size_t>(e) * dim + d];
    ++count[l];
  }
  for (int l = 0; l < levels; ++l) {
    if (count[l] == 0) {
      base[l].clear();
      continue;
    }
    for (float& v : base[l]) v /= count[l];
  }
  return base;
}

absl::StatusOr<PerturbationResult> RunPerturbationStudy(
    const std::string& env_id, const std::vector<std::vector<float>>& base,
    const std::vector<float>& dim_std, const PerturbationOptions& options,
    const ConditionalPolicy& policy) {
  if (base.empty()) return absl::InvalidArgumentError("no base conditioning");
  if (options.episodes < 1)
    return absl::InvalidArgumentError("episodes must be positive");
  const size_t dims = dim_std.size();
  for (size_t l = 0; l < base.size(); ++l) {
    if (base[l].size() != dims) {
      return absl::InvalidArgumentError(
          absl::StrCat("base conditioning of level ", l, " has width ",
                       base[l].size(), ", the scales ", dims));
    }
  }
  for (size_t d = 0; d < dims; ++d) {
    if (!(dim_std[d] > 0) || !std::isfinite(dim_std[d])) {
      return absl::InvalidArgumentError(
          absl::StrCat("scale of dimension ", d,
                       " must be positive and finite, is ", dim_std[d]));
    }
  }
  PerturbationResult result;
  result.dims = static_cast<int>(dims);
  result.levels = static_cast<int>(base.size());
  for (size_t l = 0; l < base.size(); ++l) {
    auto cell = RunCell(env_id, base[l], options, policy);
    if (!cell.ok()) return cell.status();
    cell->level = static_cast<int>(l);
    result.cells.push_back(*cell);
    for (size_t d = 0; d < dims; ++d) {
      for (double shift : options.shifts) {
        if (shift == 0) continue;
        std::vector<float> cond = base[l];
        cond[d] += static_cast<float>(shift * dim_std[d]);
        auto shifted = RunCell(env_id, cond, options, policy);
        if (!shifted.ok()) return shifted.status();
        shifted->level = static_cast<int>(l);
        shifted->dim = static_cast<int>(d);
        shifted->shift = shift;
        result.cells.push_back(*shifted);
      }
    }
  }
  return result;
}

absl::Status WritePerturbationCsv(const std::string& path,
                                  const PerturbationResult& result) {
  std::string text =
      "level,dim,shift,return_mean,return_std,speed_mean,pitch_mean,"
      "length_mean\n";
  for (const auto& c : result.cells) {
    absl::StrAppend(
        &text,
        absl::StrFormat("%d,%d,%g,%.10g,%.10g,%.10g,%.10g,%.10g\n", c.level,
                        c.dim, c.shift, c.return_mean, c.return_std,
                        c.speed_mean, c.pitch_mean, c.length_mean));
  }
  return WriteFileAtomically(path, text);
}

std::string PerturbationMarkdown(const PerturbationResult& result,
                                 const std::vector<std::string>& level_names,
                                 const std::string& title) {
  std::vector<double> shifts;
  for (const auto& c : result.cells) {
    if (c.level == 0 && c.dim == 0) shifts.push_back(c.shift);
  }
  std::string md = absl::StrCat("### ", title, "\n\n");
  for (int l = 0; l < result.levels; ++l) {
    const PerturbationCell* b = result.Find(l, -1, 0);
    if (b == nullptr) continue;
    const std::string name = l < static_cast<int>(level_names.size())
                                 ? level_names[l]
                                 : absl::StrCat(l);
    absl::StrAppend(
        &md, absl::StrFormat("*%s* (unshifted: return %.0f +- %.0f, speed %.2f "
                             "m/s, pitch %.3f rad, length %.0f)\n\n",
                             name, b->return_mean, b->return_std, b->speed_mean,
                             b->pitch_mean, b->length_mean));
    md += "| dim |";
    for (const char* metric : {"return", "speed", "pitch"}) {
      for (double s : shifts)
        absl::StrAppend(&md, absl::StrFormat(" %s %+g sd |", metric, s));
    }
    md += "\n|---|";
    for (size_t i = 0; i < 3 * shifts.size(); ++i) md += "---|";
    md += "\n";
    for (int d = 0; d < result.dims; ++d) {
      absl::StrAppend(&md, "| ", d, " |");
      for (int m = 0; m < 3; ++m) {
        for (double s : shifts) {
          const PerturbationCell* c = result.Find(l, d, s);
          const double v = c == nullptr ? NAN
                           : m == 0     ? c->return_mean
                           : m == 1     ? c->speed_mean
                                        : c->pitch_mean;
          absl::StrAppend(&md, m == 0 ? absl::StrFormat(" %.0f |", v)
                                      : absl::StrFormat(" %.3f |", v));
        }
      }
      md += "\n";
    }
    md += "\n";
  }
  return md;
}

absl::StatusOr<PerturbationResult> RunBundlePerturbationStudy(
    const Bundle& bundle, const TrajectoryDataset& data,
    const std::string& dataset_path, const PerturbationOptions& options) {
  const auto& m = bundle.manifest();
  if (m.env_id() != data.attrs.env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(m.name(), "/", m.version(), " is a model of ", m.env_id(),
                     ", ", dataset_path, " a dataset of ", data.attrs.env_id));
  }
  if (m.embedding_stats().std_size() != m.embedding_dim()) {
    return absl::FailedPreconditionError(absl::StrCat(
        m.name(), "/", m.version(),
        ": the manifest has no embedding_stats to scale the shifts by"));
  }
  VTE_ASSIGN_OR_RETURN(const DatasetEmbeddings raw,
                       EmbedDataset(bundle, data, /*batch_size=*/16));
  const std::vector<std::vector<float>> base =
      DemonstrationMeanEmbeddings(data, raw);
  for (size_t l = 0; l < base.size(); ++l) {
    if (base[l].empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(dataset_path, " has no held-out demonstration of level ",
                       data.attrs.level_names[l]));
    }
  }
  const std::vector<float> dim_std(m.embedding_stats().std().begin(),
                                   m.embedding_stats().std().end());
  absl::Status act_error;
  VTE_ASSIGN_OR_RETURN(
      PerturbationResult result,
      RunPerturbationStudy(data.attrs.env_id, base, dim_std, options,
                           BundleActPolicy(bundle, &act_error)));
  VTE_RETURN_IF_ERROR(act_error);
  return result;
}

}  // namespace vte
