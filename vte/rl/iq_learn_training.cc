#include "vte/rl/iq_learn_training.h"

#include <time.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/message_differencer.h"
#include "vte/env/action_box.h"
#include "vte/env/tasks.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/rl/iq_learn.h"
#include "vte/rl/off_policy_config.h"
#include "vte/rl/sac.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/obs_standardizer.h"
#include "vte/train/online_run_state.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/malloc_tuning.h"
#include "vte/util/progress.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::IqLearnConfig;
using vte::v1::IqLearnRunInfo;
using vte::v1::TrainingCheckpoint;

constexpr uint64_t kEvalSeedBase = 2'000'000'000ULL;

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

std::vector<std::string> EvalColumns(const std::vector<std::string>& levels) {
  std::vector<std::string> c = {"step", "wall_seconds", "error_mean",
                                "error_std", "return_mean"};
  for (const auto& l : levels) c.push_back("return_" + l);
  for (const auto& l : levels) c.push_back("error_" + l);
  for (const char* n :
       {"critic_loss", "expert_term", "value_term", "chi2_term", "actor_loss",
        "entropy", "q_expert", "q_policy", "reward_expert", "reward_policy",
        "train_return_last", "updates_per_second", "update_cpu_ms"})
    c.push_back(n);
  return c;
}

void WriteCurves(const std::string& out, const std::string& env_id,
                 const std::vector<std::string>& levels,
                 const std::vector<double>& demo_returns) {
  auto table = CsvWriter::Read(out + "/eval.csv");
  if (!table.ok() || table->rows.empty()) return;
  const int s = table->Column("step");
  std::vector<Series> returns;
  ChartOptions opt;
  for (size_t l = 0; l < levels.size(); ++l) {
    Series series{levels[l], {}, {}, {}};
    const int col = table->Column("return_" + levels[l]);
    for (const auto& row : table->rows) {
      series.x.push_back(row[s]);
      series.y.push_back(row[col]);
    }
    returns.push_back(std::move(series));
    opt.h_lines.push_back(
        {demo_returns[l], absl::StrCat("demonstrations: ", levels[l])});
  }
  opt.title = absl::StrCat("Conditional IQ-Learn on ", env_id,
                           ": return per demonstration level");
  opt.x_label = "environment steps";
  opt.y_label = "evaluation return";
  WriteSvg(out + "/returns.svg", LinePlotSvg(returns, opt)).IgnoreError();

  Series err{"relative error (%)", {}, {}, {}};
  const int m = table->Column("error_mean"), sd = table->Column("error_std");
  for (const auto& row : table->rows) {
    err.x.push_back(row[s]);
    err.y.push_back(100.0 * row[m]);
    err.y_err.push_back(100.0 * row[sd]);
  }
  ChartOptions eopt;
  eopt.title =
      absl::StrCat("Conditional IQ-Learn on ", env_id, ": imitation error");
  eopt.x_label = "environment steps";
  eopt.y_label = "|R_demo - R| / R_demo (%)";
  eopt.y_min = 0.0;
  WriteSvg(out + "/imitation_error.svg", LinePlotSvg({err}, eopt))
      .IgnoreError();
}

absl::Status CheckRunInfoMatches(const IqLearnRunInfo& stored,
                                 const IqLearnRunInfo& now,
                                 const std::string& out) {
  if (stored.env_id() != now.env_id() || stored.obs_dim() != now.obs_dim() ||
      stored.act_dim() != now.act_dim() ||
      stored.conditioning() != now.conditioning() ||
      stored.cond_dim() != now.cond_dim() ||
      stored.hidden_width() != now.hidden_width() ||
      stored.hidden_layers() != now.hidden_layers() ||
      !google::protobuf::util::MessageDifferencer::Equals(
          stored.observation_stats(), now.observation_stats())) {
    return absl::FailedPreconditionError(absl::StrCat(
        out,
        "/run.pbtxt describes another setting (env, dims, conditioning, "
        "network or observation statistics) than this resume"));
  }
  return absl::OkStatus();
}

// A resume continues the stored run: every setting must be the stored one,
// except total_steps, which may be raised to lengthen a (finished) run.
absl::Status CheckResumeConfig(const IqLearnConfig& now, int64_t step,
                               const std::string& out) {
  VTE_ASSIGN_OR_RETURN(IqLearnConfig stored,
                       ReadTextProto<IqLearnConfig>(out + "/config.pbtxt"));
  if (now.off_policy().total_steps() < step) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "total_steps %d is below the step %d the run in %s has reached",
        now.off_policy().total_steps(), step, out));
  }
  const bool lengthened =
      stored.off_policy().total_steps() != now.off_policy().total_steps();
  stored.mutable_off_policy()->set_total_steps(now.off_policy().total_steps());
  if (!google::protobuf::util::MessageDifferencer::Equals(stored, now)) {
    return absl::FailedPreconditionError(absl::StrCat(
        out,
        "/config.pbtxt differs from the config given for this resume in more "
        "than total_steps"));
  }
  return lengthened ? WriteTextProto(out + "/config.pbtxt", now)
                    : absl::OkStatus();
}

// How TrainIqLearn opens its output folder.
enum class RunStart {
  kFresh,      // a new run (also one stopped before its first checkpoint)
  kResume,     // out_dir holds a complete checkpoint: continue bit-exactly
  kWarmStart,  // no checkpoint but a milestone: continue its run in out_dir
};

// The output folder, ready for the loop: its run files are written (or
// checked against the given config and inputs) and its conditioning read.
struct OpenedRun {
  RunStart start = RunStart::kFresh;
  // kResume: the checkpoint folder; kWarmStart: the milestone folder.
  std::string from;
  // The state stored in `from` (meaningless for kFresh).
  TrainingCheckpoint ckpt;
  // One row per dataset episode, as out_dir/conditioning.csv holds it.
  ConditioningTable cond;
  // The run-folder files a milestone carries.
  std::vector<std::string> run_files;

  bool continues_earlier_run() const { return start != RunStart::kFresh; }
};

// A warm start continues the milestone's run: its own run files come first.
absl::Status CopyMilestoneRunFiles(const std::string& milestone,
                                   const std::vector<std::string>& run_files) {
  for (const std::string& f : run_files) {
    const std::string name = fs::path(f).filename().string();
    if (!FileExists(milestone + "/" + name)) {
      return absl::InvalidArgumentError(
          absl::StrCat(milestone, " has no ", name,
                       ": not the milestone of an IQ-Learn run"));
    }
    VTE_ASSIGN_OR_RETURN(const std::string bytes,
                         ReadFile(milestone + "/" + name));
    VTE_RETURN_IF_ERROR(WriteFileAtomically(f, bytes));
  }
  return absl::OkStatus();
}

// A fresh run writes conditioning.csv, run.pbtxt and config.pbtxt, with
// info's conditioning (kind and width) set to the table's: the given one,
// or, for a run killed before its first checkpoint and given none, the one
// it wrote then.
absl::Status WriteFreshRunFiles(const IqLearnConfig& config,
                                const ConditioningTable& given_conditioning,
                                const TrajectoryDataset& ds,
                                const std::string& out, IqLearnRunInfo* info) {
  const std::string cond_csv = out + "/conditioning.csv";
  ConditioningTable given = given_conditioning;
  if (given.values.empty() && FileExists(cond_csv)) {
    VTE_ASSIGN_OR_RETURN(const IqLearnRunInfo stored, ReadIqLearnRunInfo(out));
    VTE_ASSIGN_OR_RETURN(given,
                         ReadConditioningCsv(cond_csv, stored.conditioning()));
  }
  VTE_RETURN_IF_ERROR(ValidateConditioning(given, ds));
  info->set_conditioning(given.kind);
  info->set_cond_dim(given.dim);
  VTE_RETURN_IF_ERROR(WriteConditioningCsv(cond_csv, ds, given));
  VTE_RETURN_IF_ERROR(WriteTextProto(out + "/run.pbtxt", *info));
  return WriteTextProto(out + "/config.pbtxt", config);
}

// Resume, warm start or fresh start (options.resume, options.warm_start_dir
// and what out_dir holds decide). `info` has the dims filled in; the
// conditioning always comes back from conditioning.csv, so a fresh and a
// continued run use identical vectors.
absl::StatusOr<OpenedRun> OpenRun(const IqLearnConfig& config,
                                  const IqLearnInputs& in,
                                  const IqLearnRunOptions& options,
                                  IqLearnRunInfo info, bool writer) {
  const TrajectoryDataset& ds = *in.dataset;
  const std::string& out = options.out_dir;
  OpenedRun opened;
  auto latest = NewestValidCheckpoint(out, &opened.ckpt);
  VTE_RETURN_IF_ERROR(RefuseToOverwrite(out, latest.ok(), options.resume));
  const std::string cond_csv = out + "/conditioning.csv";
  opened.run_files = {out + "/config.pbtxt", out + "/run.pbtxt", cond_csv,
                      out + "/eval.csv"};
  if (latest.ok()) {
    opened.start = RunStart::kResume;
    opened.from = *latest;
  } else if (!options.warm_start_dir.empty()) {
    opened.start = RunStart::kWarmStart;
    opened.from = options.warm_start_dir;
    VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(opened.from, &opened.ckpt));
    if (writer) {
      VTE_RETURN_IF_ERROR(CopyMilestoneRunFiles(opened.from, opened.run_files));
    }
  }
  IqLearnRunInfo stored;
  if (!writer || opened.continues_earlier_run()) {
    // the stored run files: an earlier run's, or those rank 0 has written
    VTE_ASSIGN_OR_RETURN(stored, ReadIqLearnRunInfo(out));
    info.set_conditioning(stored.conditioning());
    info.set_cond_dim(stored.cond_dim());
  }
  if (writer && opened.continues_earlier_run()) {
    VTE_RETURN_IF_ERROR(CheckRunInfoMatches(stored, info, out));
    VTE_RETURN_IF_ERROR(CheckResumeConfig(config, opened.ckpt.step(), out));
    if (opened.start == RunStart::kResume &&
        !FileExists(out + "/milestone/state.pbtxt")) {
      // a run checkpointed by a build that wrote no milestone
      VTE_RETURN_IF_ERROR(WriteMilestone(opened.from, out + "/milestone",
                                         opened.ckpt, opened.run_files));
    }
  } else if (writer) {
    VTE_RETURN_IF_ERROR(
        WriteFreshRunFiles(config, in.conditioning, ds, out, &info));
  }
  VTE_ASSIGN_OR_RETURN(opened.cond,
                       ReadConditioningCsv(cond_csv, info.conditioning()));
  VTE_RETURN_IF_ERROR(ValidateConditioning(opened.cond, ds));
  if (opened.continues_earlier_run() && !in.conditioning.values.empty()) {
    const std::vector<float>& given = in.conditioning.values;
    for (size_t i = 0; i < opened.cond.values.size(); ++i) {
      if (given.size() != opened.cond.values.size() ||
          std::abs(given[i] - opened.cond.values[i]) > 1e-4f) {
        return absl::FailedPreconditionError(
            absl::StrCat(cond_csv,
                         " differs from the conditioning given for this resume "
                         "(another bundle?)"));
      }
    }
  }
  return opened;
}

// The expert_episodes rule: whether an episode of dataset split `split`
// (0 training, 1 held-out demonstration) goes into the expert buffer.
bool IsExpertEpisode(IqLearnConfig::ExpertEpisodes which, int split) {
  switch (which) {
    case IqLearnConfig::ALL_EPISODES:
      return true;
    case IqLearnConfig::DEMONSTRATIONS:
      return split == 1;
    case IqLearnConfig::TRAINING_EPISODES:
      return split == 0;
    default:
      return false;
  }
}

// ALGO: the expert buffer: the chosen dataset episodes, standardised, each
// transition with its own episode's conditioning
absl::StatusOr<ReplayBuffer> BuildExpertBuffer(
    IqLearnConfig::ExpertEpisodes which, const TrajectoryDataset& ds,
    const ConditioningTable& cond, const ObsStandardizer& standardize) {
  const int obs_dim = ds.attrs.obs_dim, act_dim = ds.attrs.act_dim;
  std::vector<int> expert_eps;
  int64_t expert_steps = 0;
  for (int e = 0; e < ds.num_episodes(); ++e) {
    if (IsExpertEpisode(which, ds.episodes[e].split)) {
      expert_eps.push_back(e);
      expert_steps += ds.episodes[e].length;
    }
  }
  if (expert_eps.empty())
    return absl::InvalidArgumentError(
        "no dataset episodes for expert_episodes");
  ReplayBuffer expert(expert_steps, obs_dim, act_dim, cond.dim);
  std::vector<float> o(obs_dim), n(obs_dim);
  for (int e : expert_eps) {
    const EpisodeInfo& ep = ds.episodes[e];
    for (int64_t t = ep.start; t < ep.start + ep.length; ++t) {
      standardize.Apply(
          absl::MakeConstSpan(ds.observations).subspan(t * obs_dim, obs_dim),
          o.data());
      standardize.Apply(absl::MakeConstSpan(ds.next_observations)
                            .subspan(t * obs_dim, obs_dim),
                        n.data());
      expert.Add(o,
                 absl::MakeConstSpan(ds.actions).subspan(t * act_dim, act_dim),
                 ds.rewards[t], n, ds.terminals[t] != 0, cond.Row(e));
    }
  }
  return expert;
}

// The held-out demonstrations online episodes imitate, each with its
// conditioning, and their mean return per level (the curves' references).
struct ConditionedDemonstrations {
  std::vector<Demonstration> demos;
  std::vector<double> level_return;
};

ConditionedDemonstrations MakeConditionedDemonstrations(
    const TrajectoryDataset& ds, const std::vector<int>& demo_episodes,
    const ConditioningTable& cond) {
  const int num_levels = static_cast<int>(ds.attrs.level_names.size());
  ConditionedDemonstrations d;
  d.level_return.assign(num_levels, 0.0);
  std::vector<int> level_count(num_levels, 0);
  for (int e : demo_episodes) {
    const EpisodeInfo& ep = ds.episodes[e];
    const auto row = cond.Row(e);
    d.demos.push_back({e, ep.level, ep.ret, {row.begin(), row.end()}});
    if (ep.level >= 0 && ep.level < num_levels) {
      d.level_return[ep.level] += ep.ret;
      ++level_count[ep.level];
    }
  }
  for (int l = 0; l < num_levels; ++l)
    d.level_return[l] /= std::max(level_count[l], 1);
  return d;
}

// The learner seeded for its network initialisation.
std::unique_ptr<IqLearn> SeededIqLearn(const IqLearnConfig& config, int obs_dim,
                                       int cond_dim, int act_dim) {
  torch::manual_seed(config.off_policy().seed());
  return std::make_unique<IqLearn>(obs_dim, cond_dim, act_dim,
                                   IqLearnHyper::FromConfig(config));
}

// The CleanRL-style training loop of one run and everything it drives: the
// learner, the online and expert buffers, both random streams and the
// environment. Single-threaded; errors end the run as a kill would (the
// newest checkpoint stays the resume point).
class IqLearnLoop {
 public:
  // The references must outlive the loop. Builds the learner (seeded by
  // config.off_policy().seed()), an empty online buffer and the random streams.
  IqLearnLoop(const IqLearnConfig& config, const IqLearnRunOptions& options,
              const ObsStandardizer& standardize, const TrajectoryDataset& ds,
              const OpenedRun& opened, std::unique_ptr<LocomotionEnv> env,
              ReplayBuffer expert, ConditionedDemonstrations demos)
      : config_(config),
        options_(options),
        writer_(options.group == nullptr || options.group->is_root()),
        out_(options.out_dir),
        standardize_(standardize),
        env_(std::move(env)),
        spec_(env_->spec()),
        levels_(ds.attrs.level_names),
        run_files_(opened.run_files),
        demos_(std::move(demos.demos)),
        demo_level_return_(std::move(demos.level_return)),
        cond_dim_(opened.cond.dim),
        expert_(std::move(expert)),
        iq_(SeededIqLearn(config, spec_.obs_dim, cond_dim_, spec_.act_dim)),
        buffer_(config.off_policy().buffer_capacity(), spec_.obs_dim,
                spec_.act_dim, cond_dim_),
        rng_(config.off_policy().seed() ^ 0x1C0'1EA2'0000'0000ULL),
        gen_(at::make_generator<at::CPUGeneratorImpl>(
            config.off_policy().seed() + 1)),
        origin_step_(config.off_policy().learning_starts()) {
    iq_->actor()->SetActionBox(spec_.action_low, spec_.action_high);
  }

  // Where the loop starts: a resume restores the checkpoint (agent, replay
  // buffer, counters, streams, simulator), a warm start the milestone's
  // agent, counters and streams (updates pause for learning_starts steps
  // while the empty buffer refills), a fresh run resets the environment and
  // draws the first demonstration. A continued run's eval.csv loses the
  // rows after its step.
  absl::Status Start(const OpenedRun& opened);

  // Trains to total_steps (or stop_after_steps more); policy.pt once
  // total_steps is reached.
  absl::Status Run();

 private:
  // Imitation evaluation, eval.csv row, actor snapshot and curves.
  absl::Status Evaluate(double wall, CsvWriter& csv);
  // The atomic checkpoint of the current step and the milestone beside it.
  absl::Status Checkpoint(double wall);

  const IqLearnConfig& config_;
  const IqLearnRunOptions& options_;
  const bool writer_;  // rank 0 (or the only process) writes out_dir
  const std::string& out_;
  const ObsStandardizer& standardize_;
  std::unique_ptr<LocomotionEnv> env_;
  const EnvSpec spec_;
  const std::vector<std::string>& levels_;
  const std::vector<std::string>& run_files_;
  const std::vector<Demonstration> demos_;
  const std::vector<double> demo_level_return_;
  const int cond_dim_;
  ReplayBuffer expert_;
  // initialised in this order: the learner's networks draw from the seeded
  // torch generator before the streams exist
  std::unique_ptr<IqLearn> iq_;
  ReplayBuffer buffer_;
  Rng rng_;
  at::Generator gen_;

  OnlineRunState run_;  // last_eval: the mean relative imitation error
  int demo_ = 0;        // the unfinished episode's demonstration
  // updates are due at origin_count + (step - origin_step) * updates_per_step
  int64_t origin_step_ = 0, origin_count_ = 0;

  // this process's update statistics
  absl::Time started_;
  int64_t updates_at_start_ = 0;
  IqUpdateMetrics last_metrics_;
  // CPU time of the updates since the last evaluation (this thread does all
  // the tensor work with one compute thread)
  double update_cpu_ = 0;
  int64_t updates_timed_ = 0;
};

absl::Status IqLearnLoop::Start(const OpenedRun& opened) {
  switch (opened.start) {
    case RunStart::kResume: {
      const TrainingCheckpoint& ckpt = opened.ckpt;
      VTE_RETURN_IF_ERROR(ReadOnlineCheckpointFiles(
          opened.from, [&](const std::string& p) { return iq_->Load(p); },
          &buffer_));
      VTE_RETURN_IF_ERROR(
          RestoreRunState(ckpt, &run_, &rng_, gen_, env_.get()));
      if (ckpt.update_origin_step() != 0 || ckpt.update_origin_count() != 0) {
        origin_step_ = ckpt.update_origin_step();
        origin_count_ = ckpt.update_origin_count();
      }
      break;
    }
    case RunStart::kWarmStart:
      // (OpenRun verified the milestone's files)
      RestoreFromMilestone(opened.ckpt, &run_, &rng_, gen_);
      VTE_RETURN_IF_ERROR(iq_->Load(opened.from + "/agent.pt"));
      // updates wait while the empty buffer refills for learning_starts steps
      origin_step_ = run_.step + config_.off_policy().learning_starts();
      origin_count_ = iq_->updates();
      env_->Reset(config_.off_policy().seed() +
                  static_cast<uint64_t>(run_.step));
      break;
    case RunStart::kFresh:
      env_->Reset(config_.off_policy().seed());
      demo_ = static_cast<int>(rng_.UniformInt(demos_.size()));
      return absl::OkStatus();
  }
  demo_ = opened.ckpt.episode_demo();
  if (demo_ < 0 || demo_ >= static_cast<int>(demos_.size())) {
    return absl::DataLossError(
        absl::StrCat(opened.from, ": episode_demo ", demo_, " out of range"));
  }
  if (!writer_) return absl::OkStatus();
  VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(out_ + "/eval.csv",
                                               static_cast<double>(run_.step)));
  const bool warm = opened.start == RunStart::kWarmStart;
  std::fprintf(stderr, "%s IQ-Learn on %s from step %lld (%s)\n",
               warm ? "warm start (empty replay buffer) of" : "resuming",
               spec_.id.c_str(), static_cast<long long>(run_.step),
               opened.from.c_str());
  return absl::OkStatus();
}

absl::Status IqLearnLoop::Run() {
  const IqLearnConfig& config = config_;
  const int obs_dim = spec_.obs_dim, act_dim = spec_.act_dim;
  VTE_RETURN_IF_ERROR(iq_->ShareAcross(options_.group));
  std::unique_ptr<CsvWriter> csv;
  if (writer_) {
    VTE_ASSIGN_OR_RETURN(
        csv, CsvWriter::Open(out_ + "/eval.csv", EvalColumns(levels_)));
  }
  const int64_t stop_at =
      options_.stop_after_steps >= 0
          ? std::min<int64_t>(config.off_policy().total_steps(),
                              run_.step + options_.stop_after_steps)
          : config.off_policy().total_steps();
  ProgressLine progress(absl::StrCat("iq-learn ", spec_.id),
                        config.off_policy().total_steps(), run_.step);
  started_ = absl::Now();
  updates_at_start_ = iq_->updates();

  std::vector<double> action(act_dim);
  std::vector<float> obs_f(obs_dim), act_f(act_dim), next_f(obs_dim);
  torch::Tensor obs_t = torch::empty({1, obs_dim});
  torch::Tensor cond_t = torch::empty({1, cond_dim_});
  auto set_episode_cond = [&] {
    const auto& c = demos_[demo_].cond;
    std::copy(c.begin(), c.end(), cond_t.data_ptr<float>());
  };
  set_episode_cond();

  while (run_.step < stop_at) {
    // ALGO: act (uniform in the action box before learning starts, then
    // sampled from pi(.|x, c) with c the episode's demonstration)
    standardize_.Apply(env_->observation(), obs_f.data());
    if (run_.step < config.off_policy().learning_starts()) {
      UniformAction(spec_, rng_, &action);
    } else {
      std::memcpy(obs_t.data_ptr<float>(), obs_f.data(),
                  obs_dim * sizeof(float));
      auto a = iq_->Act(obs_t, cond_t, /*deterministic=*/false, gen_);
      const float* ap = a.data_ptr<float>();
      for (int i = 0; i < act_dim; ++i) action[i] = ap[i];
    }
    VTE_ASSIGN_OR_RETURN(StepResult r, env_->Step(action));
    standardize_.Apply(env_->observation(), next_f.data());
    for (int i = 0; i < act_dim; ++i) act_f[i] = static_cast<float>(action[i]);
    // ALGO: stored with the episode's conditioning; truncation bootstraps
    buffer_.Add(obs_f, act_f, static_cast<float>(r.reward), next_f,
                r.terminated, demos_[demo_].cond);
    run_.RecordStep(r.reward, r.terminated || r.truncated);
    if (r.terminated || r.truncated) {
      env_->Reset();
      // ALGO: the next episode imitates a random held-out demonstration
      demo_ = static_cast<int>(rng_.UniformInt(demos_.size()));
      set_episode_cond();
    }

    // ALGO: updates_per_step updates per step, each on an online and an
    // expert batch
    if (run_.step > origin_step_) {
      const int64_t due =
          origin_count_ + static_cast<int64_t>(std::floor(
                              (run_.step - origin_step_) *
                              config.off_policy().updates_per_step()));
      while (iq_->updates() < due) {
        const ReplayBatch& pb =
            buffer_.Sample(config.off_policy().batch_size(), rng_);
        const ReplayBatch& eb =
            expert_.Sample(config.off_policy().batch_size(), rng_);
        const double c0 = ThreadCpuSeconds();
        VTE_ASSIGN_OR_RETURN(last_metrics_, iq_->Update(pb, eb, gen_));
        update_cpu_ += ThreadCpuSeconds() - c0;
        ++updates_timed_;
      }
    }

    // bookkeeping: imitation evaluation, checkpoint, progress line
    const double wall =
        run_.wall_before + absl::ToDoubleSeconds(absl::Now() - started_);
    const bool last = run_.step == config.off_policy().total_steps();
    if (writer_ && (run_.step % config.off_policy().eval_every() == 0 || last))
      VTE_RETURN_IF_ERROR(Evaluate(wall, *csv));
    if (writer_ &&
        (run_.step % config.off_policy().checkpoint_every() == 0 || last))
      VTE_RETURN_IF_ERROR(Checkpoint(wall));
    if (options_.progress && writer_) {
      progress.Update(
          run_.step,
          absl::StrFormat("error %.1f%% | train ep %.1f | Q exp %.3g "
                          "pol %.3g | %lld eps",
                          100.0 * run_.last_eval, run_.last_train,
                          last_metrics_.q_expert, last_metrics_.q_policy,
                          static_cast<long long>(run_.episodes)));
    }
  }
  if (writer_ && run_.step >= config.off_policy().total_steps()) {
    VTE_RETURN_IF_ERROR(SaveActor(iq_->actor(), out_ + "/policy.pt"));
  }
  if (options_.progress && writer_)
    progress.Finish(absl::StrFormat("error %.1f%%", 100.0 * run_.last_eval));
  return absl::OkStatus();
}

absl::Status IqLearnLoop::Evaluate(double wall, CsvWriter& csv) {
  const int num_levels = static_cast<int>(levels_.size());
  auto result = EvaluateImitation(
      spec_.id, demos_, config_.eval_episodes_per_demo(), kEvalSeedBase,
      num_levels, [&](const torch::Tensor& o, const torch::Tensor& c) {
        return iq_->Act(standardize_.Apply(o), c, /*deterministic=*/true, gen_);
      });
  if (!result.ok()) return result.status();
  run_.last_eval = result->overall.error_mean;
  const double secs = absl::ToDoubleSeconds(absl::Now() - started_);
  std::vector<double> row = {
      static_cast<double>(run_.step), wall, result->overall.error_mean,
      result->overall.error_std, result->overall.return_mean};
  for (const auto& s : result->per_level) row.push_back(s.return_mean);
  for (const auto& s : result->per_level) row.push_back(s.error_mean);
  const IqUpdateMetrics& m = last_metrics_;
  for (double v :
       {m.critic_loss, m.expert_term, m.value_term, m.chi2_term, m.actor_loss,
        m.entropy, m.q_expert, m.q_policy, m.reward_expert, m.reward_policy,
        run_.last_train,
        secs > 0 ? (iq_->updates() - updates_at_start_) / secs : 0.0,
        updates_timed_ > 0 ? 1000.0 * update_cpu_ / updates_timed_ : 0.0})
    row.push_back(v);
  update_cpu_ = 0;
  updates_timed_ = 0;
  VTE_RETURN_IF_ERROR(csv.Append(row));
  if (config_.off_policy().save_eval_actors()) {
    VTE_RETURN_IF_ERROR(SaveActor(
        iq_->actor(), out_ + "/actors/" + StepName("actor", run_.step, ".pt")));
  }
  WriteCurves(out_, spec_.id, levels_, demo_level_return_);
  return absl::OkStatus();
}

absl::Status IqLearnLoop::Checkpoint(double wall) {
  // a .tmp folder renamed when complete
  TrainingCheckpoint c = CaptureRunState(run_, rng_, gen_, *env_, wall);
  c.set_episode_demo(demo_);
  c.set_update_origin_step(origin_step_);
  c.set_update_origin_count(origin_count_);
  VTE_ASSIGN_OR_RETURN(
      const std::string final_dir,
      WriteOnlineCheckpoint(
          out_, &c, [&](const std::string& p) { return iq_->Save(p); }, buffer_,
          config_, config_.off_policy().keep_checkpoints()));
  return WriteMilestone(final_dir, out_ + "/milestone", c, run_files_);
}

}  // namespace

absl::Status ValidateIqLearnConfig(const IqLearnConfig& c) {
  VTE_RETURN_IF_ERROR(
      ValidateOffPolicyConfig(c.off_policy(), "IqLearnConfig.off_policy"));
  auto bad = [](const char* field, const std::string& why) {
    return BadConfigField("IqLearnConfig", field, why);
  };
  if (!(c.temperature() >= 0) || !std::isfinite(c.temperature()))
    return bad("temperature", "must be finite and >= 0");
  if (c.critic_loss() != IqLearnConfig::V0 &&
      c.critic_loss() != IqLearnConfig::VALUE)
    return bad("critic_loss", "must be V0 or VALUE");
  if (!(c.regularizer_alpha() > 0))
    return bad("regularizer_alpha", "must be positive");
  if (c.actor_update_frequency() <= 0)
    return bad("actor_update_frequency", "must be positive");
  if (c.expert_episodes() == IqLearnConfig::EXPERT_EPISODES_UNSPECIFIED)
    return bad("expert_episodes",
               "must be ALL_EPISODES, DEMONSTRATIONS or TRAINING_EPISODES");
  if (c.eval_episodes_per_demo() <= 0)
    return bad("eval_episodes_per_demo", "must be positive");
  return absl::OkStatus();
}

absl::StatusOr<IqLearnConfig> ReadIqLearnConfig(const std::string& path) {
  VTE_ASSIGN_OR_RETURN(IqLearnConfig c, ReadTextProto<IqLearnConfig>(path));
  if (auto s = ValidateIqLearnConfig(c); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", s.message()));
  }
  return c;
}

absl::StatusOr<IqLearnRunInfo> ReadIqLearnRunInfo(const std::string& run_dir) {
  return ReadTextProto<IqLearnRunInfo>(run_dir + "/run.pbtxt");
}

absl::StatusOr<ConditionalPolicy> IqRunActorPolicy(const IqLearnRunInfo& info,
                                                   const std::string& path) {
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor actor,
      LoadActor(path, info.obs_dim() + info.cond_dim(), info.act_dim(),
                info.hidden_layers(), info.hidden_width()));
  torch::Tensor obs_mean, obs_std;
  if (info.standardize_observations()) {
    const auto& st = info.observation_stats();
    obs_mean =
        torch::tensor(std::vector<float>(st.mean().begin(), st.mean().end()));
    obs_std =
        torch::tensor(std::vector<float>(st.std().begin(), st.std().end()));
  }
  return ConditionalPolicy(
      [actor, obs_mean, obs_std](const torch::Tensor& obs,
                                 const torch::Tensor& cond) mutable {
        torch::NoGradGuard no_grad;
        const torch::Tensor x =
            obs_mean.defined() ? (obs - obs_mean) / obs_std : obs;
        return actor->Deterministic(torch::cat({x, cond}, -1));
      });
}

absl::Status TrainIqLearn(const IqLearnConfig& config, const IqLearnInputs& in,
                          const IqLearnRunOptions& options) {
  VTE_RETURN_IF_ERROR(ValidateIqLearnConfig(config));
  if (in.dataset == nullptr) return absl::InvalidArgumentError("no dataset");
  const TrajectoryDataset& ds = *in.dataset;
  SetComputeThreads(config.off_policy().torch_threads() > 0
                        ? config.off_policy().torch_threads()
                        : 1);
  KeepFreedMemoryForReuse();
  const std::string& out = options.out_dir;
  const bool writer = options.group == nullptr || options.group->is_root();
  if (writer) {
    VTE_RETURN_IF_ERROR(MakeDirectories(out + "/actors"));
    VTE_RETURN_IF_ERROR(MakeDirectories(out + "/checkpoints"));
  }

  VTE_ASSIGN_OR_RETURN(std::unique_ptr<LocomotionEnv> env,
                       MakeEnv(config.off_policy().env()));
  const EnvSpec spec = env->spec();
  const int obs_dim = spec.obs_dim, act_dim = spec.act_dim;
  if (ds.attrs.env_id != spec.id || ds.attrs.obs_dim != obs_dim ||
      ds.attrs.act_dim != act_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the dataset is for ", ds.attrs.env_id, " (", ds.attrs.obs_dim, "/",
        ds.attrs.act_dim, "), the config for ", spec.id));
  }
  const std::vector<int> demo_episodes = DemonstrationEpisodes(ds);
  if (demo_episodes.empty()) {
    return absl::InvalidArgumentError(
        "the dataset has no held-out demonstrations (split 1) to condition "
        "online episodes on");
  }
  const auto& levels = ds.attrs.level_names;
  IqLearnRunInfo info = in.info;
  VTE_ASSIGN_OR_RETURN(
      const ObsStandardizer standardize,
      ObsStandardizer::Create(
          info.standardize_observations() ? &info.observation_stats() : nullptr,
          obs_dim));
  info.set_env_id(spec.id);
  info.set_obs_dim(obs_dim);
  info.set_act_dim(act_dim);
  *info.mutable_level_names() = {levels.begin(), levels.end()};
  info.set_hidden_width(config.off_policy().hidden_width());
  info.set_hidden_layers(config.off_policy().hidden_layers());

  // rank 0 opens the run folder first, the others read it once it has
  if (!writer) VTE_RETURN_IF_ERROR(options.group->Barrier());
  VTE_ASSIGN_OR_RETURN(const OpenedRun opened,
                       OpenRun(config, in, options, std::move(info), writer));
  if (writer && options.group != nullptr)
    VTE_RETURN_IF_ERROR(options.group->Barrier());
  VTE_ASSIGN_OR_RETURN(ReplayBuffer expert,
                       BuildExpertBuffer(config.expert_episodes(), ds,
                                         opened.cond, standardize));
  IqLearnLoop loop(
      config, options, standardize, ds, opened, std::move(env),
      std::move(expert),
      MakeConditionedDemonstrations(ds, demo_episodes, opened.cond));
  VTE_RETURN_IF_ERROR(loop.Start(opened));
  return loop.Run();
}

}  // namespace vte
