#include "vte/client/rollout_report.h"

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace vte::client {

std::string FormatDemonstration(const std::string& demo_spec,
                                const Demonstration& demo,
                                const DemonstrationEmbedding& embedding) {
  const EpisodeInfo& info = demo.info();
  return absl::StrFormat(
      "demo %s: level %s, return %.1f, length %d\n"
      "model %s version %d (%s), embedding [%s]\n",
      demo_spec, demo.level_name(), info.ret, info.length, embedding.model,
      embedding.version, embedding.metadata.env_id(),
      absl::StrJoin(embedding.embedding, ", ", [](std::string* o, float x) {
        absl::StrAppendFormat(o, "%.3f", x);
      }));
}

std::string FormatEpisode(int index, int episodes, const RolloutEpisode& ep) {
  return absl::StrFormat(
      "episode %d/%d seed %d: return %.1f  length %d  (%s)\n", index + 1,
      episodes, ep.seed, ep.ret, ep.length,
      ep.terminated ? "terminated" : "time limit");
}

std::string FormatStreamUpdate(const v1::StreamEmbedResponse& u) {
  const v1::Classification& c = u.classification();
  const float p =
      c.level() < c.probabilities_size() ? c.probabilities(c.level()) : 0.0f;
  return absl::StrFormat(
      "  %s step %4d: level %-8s p=%.2f  [%s]  predicted return %.1f\n",
      u.final() ? "final" : "live ", u.steps(), c.level_name(), p,
      absl::StrJoin(
          c.probabilities(), " ",
          [](std::string* o, float x) { absl::StrAppendFormat(o, "%.2f", x); }),
      u.predicted_return());
}

std::string FormatRolloutSummary(const RolloutSeries& series) {
  return absl::StrFormat(
      "mean return %.1f +- %.1f over %d episodes; demo return %.1f; relative "
      "error %.1f %%\n",
      series.mean_return(), series.std_return(), series.episodes,
      series.demo_return, series.relative_error_percent());
}

}  // namespace vte::client
