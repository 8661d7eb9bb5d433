// What vte-trainer prints after a representation stage, the same from the
// single-stage commands and from `vte-trainer pipeline`.
#ifndef VTE_TRAINER_STAGE_SUMMARIES_H_
#define VTE_TRAINER_STAGE_SUMMARIES_H_

#include "vte/models/pipeline_stages.h"

namespace vte::trainer {

// Trajectories, steps, seconds per epoch and the selected checkpoint.
void PrintLoveSummary(const LoveTrainingResult& result);
// Split sizes, test accuracy and return error, embedding spread.
void PrintHeadsSummary(const HeadsStageReport& heads);

}  // namespace vte::trainer

#endif  // VTE_TRAINER_STAGE_SUMMARIES_H_
