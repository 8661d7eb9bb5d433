// The text vte-client rollout prints: the demonstration and its embedding,
// one line per episode, the live StreamEmbed estimates and the summary.
// Every function returns whole lines, each ending in '\n'.
//
// Pure formatting of values the caller owns; thread-compatible.
#ifndef VTE_CLIENT_ROLLOUT_REPORT_H_
#define VTE_CLIENT_ROLLOUT_REPORT_H_

#include <string>

#include "vte/client/demonstration.h"
#include "vte/client/rollout.h"
#include "vte/client/rollout_series.h"
#include "vte/v1/vte_service.pb.h"

namespace vte::client {

// "demo <spec>: level ..., return ..., length ..." and "model <model>
// version <v> (<env>), embedding [...]".
std::string FormatDemonstration(const std::string& demo_spec,
                                const Demonstration& demo,
                                const DemonstrationEmbedding& embedding);

// "episode <i + 1>/<episodes> seed <seed>: return ...  length ...  (...)".
std::string FormatEpisode(int index, int episodes, const RolloutEpisode& ep);

// One live (or the final) StreamEmbed estimate of an episode.
std::string FormatStreamUpdate(const v1::StreamEmbedResponse& update);

// "mean return ... +- ... over <n> episodes; demo return ...; relative
// error ... %".
std::string FormatRolloutSummary(const RolloutSeries& series);

}  // namespace vte::client

#endif  // VTE_CLIENT_ROLLOUT_REPORT_H_
