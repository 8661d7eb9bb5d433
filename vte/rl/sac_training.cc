#include "vte/rl/sac_training.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/env/action_box.h"
#include "vte/env/tasks.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/rl/off_policy_config.h"
#include "vte/rl/sac.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/online_run_state.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {
namespace {

using vte::v1::SacConfig;
using vte::v1::TrainingCheckpoint;

constexpr uint64_t kEvalSeedBase = 1'000'000'000ULL;
const std::vector<std::string> kEvalColumns = {"step",
                                               "wall_seconds",
                                               "eval_return_mean",
                                               "eval_return_std",
                                               "eval_length",
                                               "sample_return_mean",
                                               "sample_return_std",
                                               "alpha",
                                               "critic_loss",
                                               "actor_loss",
                                               "entropy",
                                               "train_return_last",
                                               "updates_per_second"};

void WriteLearningCurve(const std::string& out_dir, const std::string& env_id) {
  auto table = CsvWriter::Read(out_dir + "/eval.csv");
  if (!table.ok() || table->rows.empty()) return;
  Series det{"deterministic (10 episodes)", {}, {}, {}};
  Series sam{"sampled actions (5 episodes)", {}, {}, {}};
  const int s = table->Column("step"), m = table->Column("eval_return_mean"),
            sd = table->Column("eval_return_std"),
            sm = table->Column("sample_return_mean");
  for (const auto& row : table->rows) {
    det.x.push_back(row[s]);
    det.y.push_back(row[m]);
    det.y_err.push_back(row[sd]);
    sam.x.push_back(row[s]);
    sam.y.push_back(row[sm]);
  }
  ChartOptions opt;
  opt.title = absl::StrCat("SAC on ", env_id, ": evaluation return");
  opt.x_label = "environment steps";
  opt.y_label = "return";
  WriteSvg(out_dir + "/learning_curve.svg", LinePlotSvg({det, sam}, opt))
      .IgnoreError();
}

// A new run folder's config.pbtxt, and eval.csv cut back to `step` (-1:
// nothing to keep).
absl::Status StartRunFolder(const std::string& out, const SacConfig& config,
                            int64_t step) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(config, &text);
  VTE_RETURN_IF_ERROR(WriteFileAtomically(out + "/config.pbtxt", text));
  if (step < 0) return absl::OkStatus();
  return CsvWriter::TruncateAfter(out + "/eval.csv", static_cast<double>(step));
}

}  // namespace

absl::Status ValidateSacConfig(const SacConfig& c) {
  VTE_RETURN_IF_ERROR(
      ValidateOffPolicyConfig(c.off_policy(), "SacConfig.off_policy"));
  auto bad = [](const char* field, const std::string& why) {
    return BadConfigField("SacConfig", field, why);
  };
  if (c.autotune_alpha() && !(c.alpha_lr() > 0))
    return bad("alpha_lr", "must be positive with autotune_alpha");
  if (c.policy_frequency() < 0) return bad("policy_frequency", "must be >= 0");
  if (!(c.init_alpha() > 0)) return bad("init_alpha", "must be positive");
  if (c.eval_episodes() <= 0) return bad("eval_episodes", "must be positive");
  return absl::OkStatus();
}

absl::StatusOr<SacConfig> ReadSacConfig(const std::string& path) {
  VTE_ASSIGN_OR_RETURN(SacConfig c, ReadTextProto<SacConfig>(path));
  if (auto s = ValidateSacConfig(c); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", s.message()));
  }
  return c;
}

absl::StatusOr<std::string> LatestValidCheckpoint(const std::string& out_dir) {
  TrainingCheckpoint ckpt;
  return NewestValidCheckpoint(out_dir, &ckpt);
}

absl::Status TrainSac(const SacConfig& config, const SacRunOptions& options) {
  VTE_RETURN_IF_ERROR(ValidateSacConfig(config));
  SetComputeThreads(config.off_policy().torch_threads() > 0
                        ? config.off_policy().torch_threads()
                        : 1);
  const std::string& out = options.out_dir;
  // rank 0 of a data-parallel run alone writes
  const bool writer = options.group == nullptr || options.group->is_root();
  if (writer) {
    VTE_RETURN_IF_ERROR(MakeDirectories(out + "/actors"));
    VTE_RETURN_IF_ERROR(MakeDirectories(out + "/checkpoints"));
  }

  VTE_ASSIGN_OR_RETURN(std::unique_ptr<LocomotionEnv> env,
                       MakeEnv(config.off_policy().env()));
  const EnvSpec spec = env->spec();
  const int obs_dim = spec.obs_dim, act_dim = spec.act_dim;

  torch::manual_seed(config.off_policy().seed());  // network initialisation
  Sac sac(obs_dim, act_dim, SacHyper::FromConfig(config));
  sac.actor()->SetActionBox(spec.action_low, spec.action_high);
  ReplayBuffer buffer(config.off_policy().buffer_capacity(), obs_dim, act_dim);
  Rng rng(config.off_policy().seed() ^ 0x5AC0'5AC0'5AC0'5AC0ULL);
  at::Generator gen =
      at::make_generator<at::CPUGeneratorImpl>(config.off_policy().seed() + 1);

  OnlineRunState run;
  int64_t origin_step = config.off_policy().learning_starts(), origin_count = 0;

  // bookkeeping: resume or start
  auto latest = LatestValidCheckpoint(out);
  VTE_RETURN_IF_ERROR(RefuseToOverwrite(out, latest.ok(), options.resume));
  if (latest.ok()) {
    TrainingCheckpoint ckpt;
    VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(*latest, &ckpt));
    VTE_RETURN_IF_ERROR(ReadOnlineCheckpointFiles(
        *latest, [&](const std::string& p) { return sac.Load(p); }, &buffer));
    VTE_RETURN_IF_ERROR(RestoreRunState(ckpt, &run, &rng, gen, env.get()));
    if (ckpt.update_origin_step() != 0 || ckpt.update_origin_count() != 0) {
      origin_step = ckpt.update_origin_step();
      origin_count = ckpt.update_origin_count();
    }
    if (writer) {
      VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(
          out + "/eval.csv", static_cast<double>(run.step)));
      std::fprintf(stderr, "resuming %s from step %lld (%s)\n", spec.id.c_str(),
                   static_cast<long long>(run.step), latest->c_str());
    }
  } else if (!options.warm_start_dir.empty()) {
    TrainingCheckpoint ckpt;
    VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(options.warm_start_dir, &ckpt));
    RestoreFromMilestone(ckpt, &run, &rng, gen);
    VTE_RETURN_IF_ERROR(sac.Load(options.warm_start_dir + "/agent.pt"));
    origin_step = run.step + config.off_policy().learning_starts();
    origin_count = sac.updates();
    env->Reset(config.off_policy().seed() + static_cast<uint64_t>(run.step));
    if (writer) VTE_RETURN_IF_ERROR(StartRunFolder(out, config, run.step));
    if (writer)
      std::fprintf(stderr,
                   "warm start of %s from milestone %s at step %lld (empty "
                   "replay buffer)\n",
                   spec.id.c_str(), options.warm_start_dir.c_str(),
                   static_cast<long long>(run.step));
  } else {
    env->Reset(config.off_policy().seed());
    if (writer) VTE_RETURN_IF_ERROR(StartRunFolder(out, config, -1));
  }
  VTE_RETURN_IF_ERROR(sac.ShareAcross(options.group));
  std::unique_ptr<CsvWriter> csv;
  if (writer) {
    VTE_ASSIGN_OR_RETURN(csv, CsvWriter::Open(out + "/eval.csv", kEvalColumns));
  }

  const int64_t stop_at =
      options.stop_after_steps >= 0
          ? std::min<int64_t>(config.off_policy().total_steps(),
                              run.step + options.stop_after_steps)
          : config.off_policy().total_steps();
  ProgressLine progress(absl::StrCat("sac ", spec.id),
                        config.off_policy().total_steps(), run.step);
  const absl::Time started = absl::Now();
  int64_t updates_at_start = sac.updates();
  SacUpdateMetrics last_metrics;

  std::vector<double> action(act_dim);
  std::vector<float> obs_f(obs_dim), act_f(act_dim), next_f(obs_dim);
  torch::Tensor obs_t = torch::empty({1, obs_dim});

  while (run.step < stop_at) {
    // ALGO: act (uniform in the action box before learning starts, then
    // sampled from pi)
    auto obs = env->observation();
    for (int i = 0; i < obs_dim; ++i) obs_f[i] = static_cast<float>(obs[i]);
    if (run.step < config.off_policy().learning_starts()) {
      UniformAction(spec, rng, &action);
    } else {
      std::memcpy(obs_t.data_ptr<float>(), obs_f.data(),
                  obs_dim * sizeof(float));
      auto a = sac.Act(obs_t, /*deterministic=*/false, gen);
      const float* ap = a.data_ptr<float>();
      for (int i = 0; i < act_dim; ++i) action[i] = ap[i];
    }
    VTE_ASSIGN_OR_RETURN(StepResult r, env->Step(action));
    auto next = env->observation();
    for (int i = 0; i < obs_dim; ++i) next_f[i] = static_cast<float>(next[i]);
    for (int i = 0; i < act_dim; ++i) act_f[i] = static_cast<float>(action[i]);
    // ALGO: truncation bootstraps, termination does not
    buffer.Add(obs_f, act_f, static_cast<float>(r.reward), next_f,
               r.terminated);
    run.RecordStep(r.reward, r.terminated || r.truncated);
    if (r.terminated || r.truncated) {
      env->Reset();
    }

    // ALGO: updates_per_step gradient updates per environment step
    if (run.step > origin_step) {
      const auto due = origin_count +
                       static_cast<int64_t>(
                           std::floor((run.step - origin_step) *
                                      config.off_policy().updates_per_step()));
      while (sac.updates() < due) {
        VTE_ASSIGN_OR_RETURN(
            last_metrics,
            sac.Update(buffer.Sample(config.off_policy().batch_size(), rng),
                       gen));
      }
    }

    // bookkeeping: evaluation, actor snapshot, log, plot
    const double wall =
        run.wall_before + absl::ToDoubleSeconds(absl::Now() - started);
    if (writer && run.step % config.off_policy().eval_every() == 0) {
      auto det = RunEpisodes(
          spec.id, config.eval_episodes(), kEvalSeedBase,
          [&](const torch::Tensor& o) { return sac.Act(o, true, gen); });
      if (!det.ok()) return det.status();
      // sampled-action returns (what collection sees), with their own generator
      at::Generator eval_gen = at::make_generator<at::CPUGeneratorImpl>(
          config.off_policy().seed() + run.step);
      auto sam = RunEpisodes(
          spec.id, 5, kEvalSeedBase + 100,
          [&](const torch::Tensor& o) { return sac.Act(o, false, eval_gen); });
      if (!sam.ok()) return sam.status();
      run.last_eval = det->mean_return();
      const double secs = absl::ToDoubleSeconds(absl::Now() - started);
      VTE_RETURN_IF_ERROR(csv->Append(
          {static_cast<double>(run.step), wall, det->mean_return(),
           det->std_return(), det->mean_length(), sam->mean_return(),
           sam->std_return(), sac.alpha(), last_metrics.critic_loss,
           last_metrics.actor_loss, last_metrics.entropy, run.last_train,
           secs > 0 ? (sac.updates() - updates_at_start) / secs : 0.0}));
      if (config.off_policy().save_eval_actors()) {
        VTE_RETURN_IF_ERROR(
            SaveActor(sac.actor(),
                      out + "/actors/" + StepName("actor", run.step, ".pt")));
      }
      WriteLearningCurve(out, spec.id);
    }

    // bookkeeping: atomic checkpoint (a .tmp folder renamed when complete)
    if (writer && (run.step % config.off_policy().checkpoint_every() == 0 ||
                   run.step == config.off_policy().total_steps())) {
      TrainingCheckpoint ckpt = CaptureRunState(run, rng, gen, *env, wall);
      ckpt.set_update_origin_step(origin_step);
      ckpt.set_update_origin_count(origin_count);
      VTE_ASSIGN_OR_RETURN(
          const std::string final_dir,
          WriteOnlineCheckpoint(
              out, &ckpt, [&](const std::string& p) { return sac.Save(p); },
              buffer, config, config.off_policy().keep_checkpoints()));
      VTE_RETURN_IF_ERROR(WriteMilestone(final_dir, out + "/milestone", ckpt));
    }

    if (options.progress && writer) {
      progress.Update(
          run.step,
          absl::StrFormat("eval %.1f | train ep %.1f | alpha %.3g | %lld eps",
                          run.last_eval, run.last_train, last_metrics.alpha,
                          static_cast<long long>(run.episodes)));
    }
  }
  if (options.progress && writer)
    progress.Finish(absl::StrFormat("eval %.1f", run.last_eval));
  return absl::OkStatus();
}

}  // namespace vte
