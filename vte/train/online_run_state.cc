#include "vte/train/online_run_state.h"

#include <google/protobuf/text_format.h>

#include <filesystem>
#include <system_error>

#include "vte/train/checkpoint_folder.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {

using vte::v1::TrainingCheckpoint;

TrainingCheckpoint CaptureRunState(const OnlineRunState& run, const Rng& rng,
                                   at::Generator& gen, const LocomotionEnv& env,
                                   double wall) {
  TrainingCheckpoint c;
  c.set_step(run.step);
  c.set_episodes(run.episodes);
  ToProto(rng.state(), c.mutable_rng());
  c.set_torch_generator(GeneratorState(gen));
  ToProto(env.GetSimState(), c.mutable_env());
  c.set_episode_return(run.episode_return);
  c.set_episode_length(run.episode_length);
  c.set_last_eval_return(run.last_eval);
  c.set_last_train_return(run.last_train);
  c.set_wall_seconds(wall);
  return c;
}

namespace {

// Counters, random streams and training time; the episode in progress is
// the caller's.
void RestoreCountersAndStreams(const TrainingCheckpoint& ckpt,
                               OnlineRunState* run, Rng* rng,
                               at::Generator& gen) {
  rng->set_state(FromProto(ckpt.rng()));
  SetGeneratorState(gen, ckpt.torch_generator());
  *run = OnlineRunState{};
  run->step = ckpt.step();
  run->episodes = ckpt.episodes();
  run->last_eval = ckpt.last_eval_return();
  run->last_train = ckpt.last_train_return();
  run->wall_before = ckpt.wall_seconds();
}

}  // namespace

absl::Status RestoreRunState(const TrainingCheckpoint& ckpt,
                             OnlineRunState* run, Rng* rng, at::Generator& gen,
                             LocomotionEnv* env) {
  VTE_RETURN_IF_ERROR(env->SetSimState(FromProto(ckpt.env())));
  RestoreCountersAndStreams(ckpt, run, rng, gen);
  run->episode_return = ckpt.episode_return();
  run->episode_length = ckpt.episode_length();
  return absl::OkStatus();
}

absl::StatusOr<std::string> WriteOnlineCheckpoint(
    const std::string& out_dir, TrainingCheckpoint* ckpt,
    absl::FunctionRef<absl::Status(const std::string& path)> save_agent,
    const ReplayBuffer& buffer, const google::protobuf::Message& config,
    int keep) {
  const int64_t step = ckpt->step();
  VTE_ASSIGN_OR_RETURN(const std::string tmp_dir,
                       BeginCheckpoint(out_dir, step));
  VTE_RETURN_IF_ERROR(save_agent(tmp_dir + "/agent.pt"));
  VTE_RETURN_IF_ERROR(buffer.Save(tmp_dir + "/replay.bin"));
  ckpt->clear_files();
  VTE_RETURN_IF_ERROR(
      AddFileDigest(tmp_dir, "agent.pt", ckpt->mutable_files()));
  VTE_RETURN_IF_ERROR(
      AddFileDigest(tmp_dir, "replay.bin", ckpt->mutable_files()));
  google::protobuf::TextFormat::PrintToString(config,
                                              ckpt->mutable_config_text());
  return CommitCheckpoint(out_dir, step, *ckpt, keep);
}

absl::Status ReadOnlineCheckpointFiles(
    const std::string& dir,
    absl::FunctionRef<absl::Status(const std::string& path)> load_agent,
    ReplayBuffer* buffer) {
  VTE_RETURN_IF_ERROR(load_agent(dir + "/agent.pt"));
  return buffer->Load(dir + "/replay.bin");
}

absl::Status WriteMilestone(const std::string& ckpt_dir,
                            const std::string& milestone_dir,
                            TrainingCheckpoint ckpt,
                            const std::vector<std::string>& run_files) {
  namespace fs = std::filesystem;
  const std::string tmp = milestone_dir + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  VTE_RETURN_IF_ERROR(MakeDirectories(tmp));
  ckpt.clear_files();
  ckpt.clear_env();
  std::vector<std::string> sources = {ckpt_dir + "/agent.pt"};
  for (const std::string& f : run_files) {
    if (FileExists(f)) sources.push_back(f);
  }
  for (const std::string& source : sources) {
    const std::string name = fs::path(source).filename().string();
    VTE_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(source));
    VTE_RETURN_IF_ERROR(WriteFileAtomically(tmp + "/" + name, bytes));
    VTE_RETURN_IF_ERROR(AddFileDigest(tmp, name, ckpt.mutable_files()));
  }
  VTE_RETURN_IF_ERROR(WriteTextProto(tmp + "/state.pbtxt", ckpt));
  fs::remove_all(milestone_dir, ec);
  return CommitTemporaryFile(tmp, milestone_dir);
}

void RestoreFromMilestone(const TrainingCheckpoint& ckpt, OnlineRunState* run,
                          Rng* rng, at::Generator& gen) {
  RestoreCountersAndStreams(ckpt, run, rng, gen);
}

}  // namespace vte
