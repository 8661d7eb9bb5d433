// The representation pipeline's stages as library calls on files: each
// reads its config and dataset, checks that they (and an earlier stage's
// output it builds on) belong together, trains, and writes its run folder.
// `vte-trainer love / vte / heads / gcpc` are flags around one of these, and
// `vte-trainer pipeline` runs the ones its encoder needs, so a stage cannot
// differ between the two.
//
// Threading: one stage at a time per process (the trainers set the torch
// thread count). Errors: InvalidArgument naming the file or field for a bad
// or mismatched input, NotFound for a missing one, else the trainer's.
#ifndef VTE_MODELS_PIPELINE_STAGES_H_
#define VTE_MODELS_PIPELINE_STAGES_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/dist/distributed_options.h"
#include "vte/models/heads_training.h"
#include "vte/models/love_training.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// What a pipeline run trains and exports: VTE, or one of the baselines.
struct PipelineEncoder {
  vte::v1::ModelManifest::Encoder kind = vte::v1::ModelManifest::VTE;
  const char* flag;           // --baseline value ("" for VTE)
  const char* title;          // "VTE", "VTE-MLP", "skill pooling", ...
  const char* encoder_stage;  // the encoder's run folder (skill pooling
                              // reads VTE's: its LOVE logits are cached there)
  const char* heads_stage;    // the heads' run folder
  bool trains_love;           // LOVE first (VTE and skill pooling)
  bool gcpc;                  // the encoder is GCPC or GCPC-NR
};

// "" (VTE), "vte-mlp", "skill-pooling", "gcpc" or "gcpc-nr"; InvalidArgument
// naming the choices otherwise.
absl::StatusOr<PipelineEncoder> PipelineEncoderFromFlag(absl::string_view flag);

// How a stage runs: where, whether it continues an earlier run, and
// overrides of its config.
struct StageOptions {
  std::string out_dir;
  bool resume = false;
  bool progress = true;
  // Stop after this many steps (LOVE) or epochs (VTE, GCPC) in this
  // process; -1 runs to the end.
  int64_t stop_after = -1;
  int epochs = 0;            // > 0 overrides the config's
  std::string command_line;  // recorded in the run's manifest
  // Where this process sits in a data-parallel run (default: alone). The
  // ranks must be started with the same config and dataset (checked at
  // rendezvous); rank 0 writes the run folder.
  DistributedOptions distributed;
};

// LOVE (stage 1) on the PipelineConfig at `config_path`.
absl::StatusOr<LoveTrainingResult> RunLoveStage(const std::string& config_path,
                                                const std::string& dataset_path,
                                                const StageOptions& options);

// VTE (stage 2) on the frozen LOVE run at `love_path` (love.pt or its
// folder; its preprocessing and dimensions must be the config's and the
// dataset's), or, with `love_path` empty, VTE-MLP on (x, a).
absl::Status RunVteStage(const std::string& config_path,
                         const std::string& dataset_path,
                         const std::string& love_path,
                         const StageOptions& options);

// GCPC, or GCPC-NR without `use_return`, on the GcpcRunConfig at
// `config_path`, whose task must be `env_id`'s and the dataset's.
absl::Status RunGcpcStage(const std::string& env_id,
                          const std::string& config_path,
                          const std::string& dataset_path, bool use_return,
                          const StageOptions& options);

struct HeadsStageReport {
  std::string title;  // "<env id> <encoder title>"
  HeadsReport report;
};

// The downstream heads on the embeddings of a finished encoder run
// (`encoder_dir`: VTE, VTE-MLP or GCPC), or with `skill_pooling` on its
// mean-pooled LOVE logits; writes `out_dir`/heads.pbtxt naming the encoder.
absl::StatusOr<HeadsStageReport> RunHeadsStage(
    const std::string& config_path, const std::string& dataset_path,
    const std::string& encoder_dir, bool skill_pooling,
    const std::string& out_dir, const DistributedOptions& distributed = {});

}  // namespace vte

#endif  // VTE_MODELS_PIPELINE_STAGES_H_
