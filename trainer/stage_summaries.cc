#include "trainer/stage_summaries.h"

#include <iostream>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace vte::trainer {

void PrintLoveSummary(const LoveTrainingResult& result) {
  std::cout << absl::StrFormat(
      "%d training / %d held-out trajectories, %lld of %lld steps (%lld per "
      "epoch), %.1f s per epoch\n",
      result.train_trajectories, result.heldout_trajectories,
      static_cast<long long>(result.steps),
      static_cast<long long>(result.total_steps),
      static_cast<long long>(result.steps_per_epoch), result.seconds_per_epoch);
  if (result.best_step >= 0) {
    std::cout << absl::StrFormat(
        "%s: step %lld, held-out %s %.4f%s\n", result.model_path,
        static_cast<long long>(result.best_step),
        result.selection_is_clustering ? "clustering error" : "negative ELBO",
        result.best_selection, result.stopped_early ? " (early stop)" : "");
  }
}

void PrintHeadsSummary(const HeadsStageReport& heads) {
  const HeadsReport& r = heads.report;
  std::cout << absl::StrFormat(
      "%s: %d train / %d validation / %d test trajectories\n"
      "  classification accuracy %.2f%% (validation %.2f%%, best epoch %d)\n"
      "  return relative error   %.2f%% (validation %.2f%%, best epoch %d)\n",
      heads.title, r.split.train.size(), r.split.validation.size(),
      r.split.test.size(), 100 * r.accuracy,
      100 * r.classifier.val_metric_at_best, r.classifier.best_epoch,
      100 * r.regression_rel_error, 100 * r.regressor.val_metric_at_best,
      r.regressor.best_epoch);
  std::string means, stds;
  for (size_t d = 0; d < r.spread.std.size(); ++d) {
    absl::StrAppend(&means, d ? " " : "",
                    absl::StrFormat("%.3g", r.spread.mean[d]));
    absl::StrAppend(&stds, d ? " " : "",
                    absl::StrFormat("%.3g", r.spread.std[d]));
  }
  std::cout << "  embedding spread per dimension: mean [" << means << "], std ["
            << stds << "]\n";
}

}  // namespace vte::trainer
