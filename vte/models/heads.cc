#include "vte/models/heads.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/rl/mlp.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte {

HeadImpl::HeadImpl(int64_t in_dim, const std::vector<int64_t>& hidden,
                   int64_t out_dim)
    : in_dim_(in_dim), out_dim_(out_dim) {
  net_ = register_module("net",
                         MakeMlp(in_dim, hidden, out_dim, Activation::kReLU));
  input_mean_ = register_buffer("input_mean", torch::zeros({in_dim}));
  input_std_ = register_buffer("input_std", torch::ones({in_dim}));
  target_mean_ = register_buffer("target_mean", torch::zeros({out_dim}));
  target_std_ = register_buffer("target_std", torch::ones({out_dim}));
}

torch::Tensor HeadImpl::Standardized(const torch::Tensor& e) {
  return net_->forward((e - input_mean_) / input_std_);
}

torch::Tensor HeadImpl::forward(const torch::Tensor& e) {
  return Standardized(e) * target_std_ + target_mean_;
}

void HeadImpl::SetInputStats(const torch::Tensor& mean,
                             const torch::Tensor& std) {
  torch::NoGradGuard no_grad;
  input_mean_.copy_(mean.reshape({in_dim_}));
  input_std_.copy_(std.reshape({in_dim_}));
}

void HeadImpl::SetTargetStats(const torch::Tensor& mean,
                              const torch::Tensor& std) {
  torch::NoGradGuard no_grad;
  target_mean_.copy_(mean.reshape({out_dim_}));
  target_std_.copy_(std.reshape({out_dim_}));
}

absl::Status SaveHead(Head& head, const std::string& path) {
  const std::string tmp = TemporaryPathFor(path);
  try {
    torch::serialize::OutputArchive archive;
    head->save(archive);
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    return absl::UnavailableError(absl::StrCat(
        "cannot save head to ", path, ": ", e.what_without_backtrace()));
  }
  return CommitTemporaryFile(tmp, path);
}

absl::StatusOr<Head> LoadHead(const std::string& path, int64_t in_dim,
                              const std::vector<int64_t>& hidden,
                              int64_t out_dim) {
  if (!FileExists(path))
    return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  try {
    Head head(in_dim, hidden, out_dim);
    std::vector<std::vector<int64_t>> expected;
    for (const auto& p : head->named_parameters())
      expected.push_back(p.value().sizes().vec());
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    head->load(archive);
    size_t i = 0;
    for (const auto& p : head->named_parameters()) {
      if (p.value().sizes().vec() != expected[i++]) {
        return absl::InvalidArgumentError(absl::StrCat(
            path, ": parameter ", p.key(), " has a different shape"));
      }
    }
    head->eval();
    return head;
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cannot load head from ", path, ": ", e.what_without_backtrace()));
  }
}

torch::Tensor RelativeError(const torch::Tensor& y_hat,
                            const torch::Tensor& y) {
  return ((y_hat - y).abs() / y.abs().clamp_min(1e-8)).mean();
}

absl::Status ValidateHeadsConfig(const vte::v1::HeadsConfig& c) {
  auto bad = [](const char* field, const char* why) {
    return absl::InvalidArgumentError(
        absl::StrCat("HeadsConfig.", field, " ", why));
  };
  if (c.hidden_size() == 0)
    return bad("hidden", "needs at least one layer width");
  for (int h : c.hidden()) {
    if (h <= 0) return bad("hidden", "widths must be positive");
  }
  if (!(c.lr() > 0)) return bad("lr", "must be positive");
  if (c.batch_size() <= 0) return bad("batch_size", "must be positive");
  if (c.epochs() <= 0) return bad("epochs", "must be positive");
  if (c.test_trajectories() <= 0)
    return bad("test_trajectories", "must be positive");
  if (!(c.validation_fraction() > 0 && c.validation_fraction() < 1)) {
    return bad("validation_fraction", "must be in (0, 1)");
  }
  return absl::OkStatus();
}

namespace {

// Splits `total` into per-level counts proportional to `sizes` (largest
// remainders first, ties to the lower level), never above a level's size.
std::vector<int> Apportion(const std::vector<int>& sizes, int total) {
  const int n = std::accumulate(sizes.begin(), sizes.end(), 0);
  std::vector<int> counts(sizes.size(), 0);
  std::vector<std::pair<double, int>> remainders;
  int given = 0;
  for (size_t l = 0; l < sizes.size(); ++l) {
    const double exact =
        n > 0 ? static_cast<double>(total) * sizes[l] / n : 0.0;
    counts[l] = static_cast<int>(std::floor(exact));
    given += counts[l];
    remainders.push_back({-(exact - counts[l]), static_cast<int>(l)});
  }
  std::sort(remainders.begin(), remainders.end());
  for (size_t i = 0; given < total && i < remainders.size(); ++i) {
    const int l = remainders[i].second;
    if (counts[l] < sizes[l]) {
      ++counts[l];
      ++given;
    }
  }
  return counts;
}

}  // namespace

absl::StatusOr<HeadsSplit> SplitForHeads(absl::Span<const int> levels,
                                         const vte::v1::HeadsConfig& config) {
  if (auto s = ValidateHeadsConfig(config); !s.ok()) return s;
  const int n = static_cast<int>(levels.size());
  if (config.test_trajectories() >= n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "HeadsConfig.test_trajectories ", config.test_trajectories(),
        " leaves nothing to train on out of ", n));
  }
  std::map<int, std::vector<int>> by_level;
  for (int i = 0; i < n; ++i) {
    if (levels[i] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("example ", i, " has no level"));
    }
    by_level[levels[i]].push_back(i);
  }
  Rng rng(config.seed() ^ 0x4EAD'5EED'0000'0001ULL);
  std::vector<std::vector<int>> groups;
  std::vector<int> sizes;
  for (auto& [level, members] : by_level) {
    // Fisher-Yates with the portable generator
    for (size_t i = members.size(); i > 1; --i)
      std::swap(members[i - 1], members[rng.UniformInt(i)]);
    groups.push_back(members);
    sizes.push_back(static_cast<int>(members.size()));
  }
  const std::vector<int> test = Apportion(sizes, config.test_trajectories());
  std::vector<int> rest(sizes.size());
  for (size_t l = 0; l < sizes.size(); ++l) rest[l] = sizes[l] - test[l];
  const int rest_total = std::accumulate(rest.begin(), rest.end(), 0);
  const int n_val = std::max(
      1,
      static_cast<int>(std::lround(rest_total * config.validation_fraction())));
  const std::vector<int> val = Apportion(rest, n_val);
  HeadsSplit split;
  for (size_t l = 0; l < groups.size(); ++l) {
    const auto& g = groups[l];
    split.test.insert(split.test.end(), g.begin(), g.begin() + test[l]);
    split.validation.insert(split.validation.end(), g.begin() + test[l],
                            g.begin() + test[l] + val[l]);
    split.train.insert(split.train.end(), g.begin() + test[l] + val[l],
                       g.end());
  }
  for (auto* part : {&split.train, &split.validation, &split.test})
    std::sort(part->begin(), part->end());
  if (split.train.empty())
    return absl::InvalidArgumentError("heads split: empty training split");
  return split;
}

EmbeddingSpread ComputeSpread(const torch::Tensor& e) {
  EmbeddingSpread s;
  if (e.dim() != 2 || e.size(0) == 0) return s;
  auto x = e.to(torch::kFloat64);
  auto mean = x.mean(0), sd = x.std(0, /*unbiased=*/false),
       lo = std::get<0>(x.min(0)), hi = std::get<0>(x.max(0));
  for (int64_t d = 0; d < x.size(1); ++d) {
    s.mean.push_back(mean[d].item<double>());
    s.std.push_back(sd[d].item<double>());
    s.min.push_back(lo[d].item<double>());
    s.max.push_back(hi[d].item<double>());
  }
  s.mean_std = sd.mean().item<double>();
  s.min_std = sd.min().item<double>();
  s.max_std = sd.max().item<double>();
  return s;
}

}  // namespace vte
