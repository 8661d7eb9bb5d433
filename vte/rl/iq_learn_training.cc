#include "vte/rl/iq_learn_training.h"

#include <time.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/message_differencer.h"
#include "vte/env/tasks.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/rl/iq_learn.h"
#include "vte/rl/off_policy_config_checks.h"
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
  if (now.total_steps() < step) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "total_steps %d is below the step %d the run in %s has reached",
        now.total_steps(), step, out));
  }
  const bool lengthened = stored.total_steps() != now.total_steps();
  stored.set_total_steps(now.total_steps());
  if (!google::protobuf::util::MessageDifferencer::Equals(stored, now)) {
    return absl::FailedPreconditionError(absl::StrCat(
        out,
        "/config.pbtxt differs from the config given for this resume in more "
        "than total_steps"));
  }
  return lengthened ? WriteTextProto(out + "/config.pbtxt", now)
                    : absl::OkStatus();
}

}  // namespace

absl::Status ValidateIqLearnConfig(const IqLearnConfig& c) {
  VTE_RETURN_IF_ERROR(ValidateOffPolicyFields(c, "IqLearnConfig"));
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

absl::Status TrainIqLearn(const IqLearnConfig& config, const IqLearnInputs& in,
                          const IqLearnRunOptions& options) {
  VTE_RETURN_IF_ERROR(ValidateIqLearnConfig(config));
  if (in.dataset == nullptr) return absl::InvalidArgumentError("no dataset");
  const TrajectoryDataset& ds = *in.dataset;
  SetComputeThreads(config.torch_threads() > 0 ? config.torch_threads() : 1);
  KeepFreedMemoryForReuse();
  const std::string& out = options.out_dir;
  VTE_RETURN_IF_ERROR(MakeDirectories(out + "/actors"));
  VTE_RETURN_IF_ERROR(MakeDirectories(out + "/checkpoints"));

  VTE_ASSIGN_OR_RETURN(std::unique_ptr<LocomotionEnv> env,
                       MakeEnv(config.env()));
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
  const int num_levels = static_cast<int>(levels.size());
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
  info.set_hidden_width(config.hidden_width());
  info.set_hidden_layers(config.hidden_layers());

  // bookkeeping: resume or start; the conditioning always comes back from
  // conditioning.csv so a fresh and a resumed run use identical vectors
  TrainingCheckpoint ckpt;
  auto latest = NewestValidCheckpoint(out, &ckpt);
  VTE_RETURN_IF_ERROR(RefuseToOverwrite(out, latest.ok(), options.resume));
  const std::string cond_csv = out + "/conditioning.csv";
  const std::vector<std::string> run_files = {
      out + "/config.pbtxt", out + "/run.pbtxt", cond_csv, out + "/eval.csv"};
  const bool warm = !latest.ok() && !options.warm_start_dir.empty();
  const bool continuing = latest.ok() || warm;  // an earlier run's folder
  if (warm) {
    // the milestone's run continues here: its own files come first
    const std::string& m = options.warm_start_dir;
    VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(m, &ckpt));
    for (const std::string& f : run_files) {
      const std::string name = fs::path(f).filename().string();
      if (!FileExists(m + "/" + name)) {
        return absl::InvalidArgumentError(absl::StrCat(
            m, " has no ", name, ": not the milestone of an IQ-Learn run"));
      }
      VTE_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(m + "/" + name));
      VTE_RETURN_IF_ERROR(WriteFileAtomically(f, bytes));
    }
  }
  if (continuing) {
    VTE_ASSIGN_OR_RETURN(const IqLearnRunInfo stored, ReadIqLearnRunInfo(out));
    info.set_conditioning(stored.conditioning());
    info.set_cond_dim(stored.cond_dim());
    VTE_RETURN_IF_ERROR(CheckRunInfoMatches(stored, info, out));
    VTE_RETURN_IF_ERROR(CheckResumeConfig(config, ckpt.step(), out));
    if (latest.ok() && !FileExists(out + "/milestone/state.pbtxt")) {
      // a run checkpointed by a build that wrote no milestone
      VTE_RETURN_IF_ERROR(
          WriteMilestone(*latest, out + "/milestone", ckpt, run_files));
    }
  } else {
    ConditioningTable given = in.conditioning;
    if (given.values.empty() && FileExists(cond_csv)) {
      // a run killed before its first checkpoint: its own conditioning
      VTE_ASSIGN_OR_RETURN(const IqLearnRunInfo stored,
                           ReadIqLearnRunInfo(out));
      VTE_ASSIGN_OR_RETURN(
          given, ReadConditioningCsv(cond_csv, stored.conditioning()));
    }
    VTE_RETURN_IF_ERROR(ValidateConditioning(given, ds));
    info.set_conditioning(given.kind);
    info.set_cond_dim(given.dim);
    VTE_RETURN_IF_ERROR(WriteConditioningCsv(cond_csv, ds, given));
    VTE_RETURN_IF_ERROR(WriteTextProto(out + "/run.pbtxt", info));
    VTE_RETURN_IF_ERROR(WriteTextProto(out + "/config.pbtxt", config));
  }
  VTE_ASSIGN_OR_RETURN(const ConditioningTable cond,
                       ReadConditioningCsv(cond_csv, info.conditioning()));
  VTE_RETURN_IF_ERROR(ValidateConditioning(cond, ds));
  if (continuing && !in.conditioning.values.empty()) {
    for (size_t i = 0; i < cond.values.size(); ++i) {
      if (in.conditioning.values.size() != cond.values.size() ||
          std::abs(in.conditioning.values[i] - cond.values[i]) > 1e-4f) {
        return absl::FailedPreconditionError(
            absl::StrCat(cond_csv,
                         " differs from the conditioning given for this resume "
                         "(another bundle?)"));
      }
    }
  }
  const int cond_dim = cond.dim;

  // ALGO: the expert buffer: demonstrations with their own conditioning
  std::vector<int> expert_eps;
  int64_t expert_steps = 0;
  for (int e = 0; e < ds.num_episodes(); ++e) {
    const int split = ds.episodes[e].split;
    if (config.expert_episodes() == IqLearnConfig::ALL_EPISODES ||
        (config.expert_episodes() == IqLearnConfig::DEMONSTRATIONS &&
         split == 1) ||
        (config.expert_episodes() == IqLearnConfig::TRAINING_EPISODES &&
         split == 0)) {
      expert_eps.push_back(e);
      expert_steps += ds.episodes[e].length;
    }
  }
  if (expert_eps.empty())
    return absl::InvalidArgumentError(
        "no dataset episodes for expert_episodes");
  ReplayBuffer expert(expert_steps, obs_dim, act_dim, cond_dim);
  {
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
        expert.Add(
            o, absl::MakeConstSpan(ds.actions).subspan(t * act_dim, act_dim),
            ds.rewards[t], n, ds.terminals[t] != 0, cond.Row(e));
      }
    }
  }
  std::vector<Demonstration> demos;
  std::vector<double> demo_level_return(num_levels, 0.0);
  std::vector<int> demo_level_count(num_levels, 0);
  for (int e : demo_episodes) {
    const EpisodeInfo& ep = ds.episodes[e];
    const auto row = cond.Row(e);
    demos.push_back({e, ep.level, ep.ret, {row.begin(), row.end()}});
    if (ep.level >= 0 && ep.level < num_levels) {
      demo_level_return[ep.level] += ep.ret;
      ++demo_level_count[ep.level];
    }
  }
  for (int l = 0; l < num_levels; ++l)
    demo_level_return[l] /= std::max(demo_level_count[l], 1);

  torch::manual_seed(config.seed());  // network initialisation
  IqLearn iq(obs_dim, cond_dim, act_dim, IqLearnHyper::FromConfig(config));
  ReplayBuffer buffer(config.buffer_capacity(), obs_dim, act_dim, cond_dim);
  Rng rng(config.seed() ^ 0x1C0'1EA2'0000'0000ULL);
  at::Generator gen =
      at::make_generator<at::CPUGeneratorImpl>(config.seed() + 1);

  OnlineRunState run;  // last_eval: the mean relative imitation error
  int demo = 0;        // the unfinished episode's demonstration
  // updates are due at origin_count + (step - origin_step) * updates_per_step
  int64_t origin_step = config.learning_starts(), origin_count = 0;
  if (latest.ok()) {
    VTE_RETURN_IF_ERROR(ReadOnlineCheckpointFiles(
        *latest, [&](const std::string& p) { return iq.Load(p); }, &buffer));
    VTE_RETURN_IF_ERROR(RestoreRunState(ckpt, &run, &rng, gen, env.get()));
    if (ckpt.update_origin_step() != 0 || ckpt.update_origin_count() != 0) {
      origin_step = ckpt.update_origin_step();
      origin_count = ckpt.update_origin_count();
    }
  } else if (warm) {
    RestoreFromMilestone(ckpt, &run, &rng, gen);  // verified above
    VTE_RETURN_IF_ERROR(iq.Load(options.warm_start_dir + "/agent.pt"));
    // the empty buffer refills for learning_starts steps before updates go on
    origin_step = run.step + config.learning_starts();
    origin_count = iq.updates();
    env->Reset(config.seed() + static_cast<uint64_t>(run.step));
  } else {
    env->Reset(config.seed());
    demo = static_cast<int>(rng.UniformInt(demos.size()));
  }
  if (continuing) {
    demo = ckpt.episode_demo();
    if (demo < 0 || demo >= static_cast<int>(demos.size())) {
      return absl::DataLossError(
          absl::StrCat(warm ? options.warm_start_dir : *latest,
                       ": episode_demo ", demo, " out of range"));
    }
    VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(
        out + "/eval.csv", static_cast<double>(run.step)));
    std::fprintf(stderr, "%s IQ-Learn on %s from step %lld (%s)\n",
                 warm ? "warm start (empty replay buffer) of" : "resuming",
                 spec.id.c_str(), static_cast<long long>(run.step),
                 warm ? options.warm_start_dir.c_str() : latest->c_str());
  }
  VTE_ASSIGN_OR_RETURN(auto csv,
                       CsvWriter::Open(out + "/eval.csv", EvalColumns(levels)));

  const int64_t stop_at =
      options.stop_after_steps >= 0
          ? std::min<int64_t>(config.total_steps(),
                              run.step + options.stop_after_steps)
          : config.total_steps();
  ProgressLine progress(absl::StrCat("iq-learn ", spec.id),
                        config.total_steps(), run.step);
  const absl::Time started = absl::Now();
  const int64_t updates_at_start = iq.updates();
  IqUpdateMetrics last_metrics;
  // CPU time of the updates since the last evaluation (this thread does
  // all the tensor work with one compute thread)
  double update_cpu = 0;
  int64_t updates_timed = 0;

  std::vector<double> action(act_dim);
  std::vector<float> obs_f(obs_dim), act_f(act_dim), next_f(obs_dim);
  torch::Tensor obs_t = torch::empty({1, obs_dim});
  torch::Tensor cond_t = torch::empty({1, cond_dim});
  auto set_episode_cond = [&] {
    const auto& c = demos[demo].cond;
    std::copy(c.begin(), c.end(), cond_t.data_ptr<float>());
  };
  set_episode_cond();

  while (run.step < stop_at) {
    // ALGO: act (uniform random before learning starts, then sampled from
    // pi(.|x, c) with c the episode's demonstration)
    standardize.Apply(env->observation(), obs_f.data());
    if (run.step < config.learning_starts()) {
      for (double& a : action) a = rng.Uniform(-1.0, 1.0);
    } else {
      std::memcpy(obs_t.data_ptr<float>(), obs_f.data(),
                  obs_dim * sizeof(float));
      auto a = iq.Act(obs_t, cond_t, /*deterministic=*/false, gen);
      const float* ap = a.data_ptr<float>();
      for (int i = 0; i < act_dim; ++i) action[i] = ap[i];
    }
    VTE_ASSIGN_OR_RETURN(StepResult r, env->Step(action));
    standardize.Apply(env->observation(), next_f.data());
    for (int i = 0; i < act_dim; ++i) act_f[i] = static_cast<float>(action[i]);
    // ALGO: stored with the episode's conditioning; truncation bootstraps
    buffer.Add(obs_f, act_f, static_cast<float>(r.reward), next_f, r.terminated,
               demos[demo].cond);
    run.episode_return += r.reward;
    ++run.episode_length;
    ++run.step;
    if (r.terminated || r.truncated) {
      run.last_train = run.episode_return;
      ++run.episodes;
      run.episode_return = 0;
      run.episode_length = 0;
      env->Reset();
      // ALGO: the next episode imitates a random held-out demonstration
      demo = static_cast<int>(rng.UniformInt(demos.size()));
      set_episode_cond();
    }

    // ALGO: updates_per_step updates per step, each on an online and an
    // expert batch
    if (run.step > origin_step) {
      const int64_t due =
          origin_count +
          static_cast<int64_t>(
              std::floor((run.step - origin_step) * config.updates_per_step()));
      while (iq.updates() < due) {
        const ReplayBatch& pb = buffer.Sample(config.batch_size(), rng);
        const ReplayBatch& eb = expert.Sample(config.batch_size(), rng);
        const double c0 = ThreadCpuSeconds();
        last_metrics = iq.Update(pb, eb, gen);
        update_cpu += ThreadCpuSeconds() - c0;
        ++updates_timed;
      }
    }

    // bookkeeping: imitation evaluation, actor snapshot, log, curves
    const double wall =
        run.wall_before + absl::ToDoubleSeconds(absl::Now() - started);
    if (run.step % config.eval_every() == 0 ||
        run.step == config.total_steps()) {
      auto result = EvaluateImitation(
          spec.id, demos, config.eval_episodes_per_demo(), kEvalSeedBase,
          num_levels, [&](const torch::Tensor& o, const torch::Tensor& c) {
            return iq.Act(standardize.Apply(o), c, /*deterministic=*/true, gen);
          });
      if (!result.ok()) return result.status();
      run.last_eval = result->overall.error_mean;
      const double secs = absl::ToDoubleSeconds(absl::Now() - started);
      std::vector<double> row = {
          static_cast<double>(run.step), wall, result->overall.error_mean,
          result->overall.error_std, result->overall.return_mean};
      for (const auto& s : result->per_level) row.push_back(s.return_mean);
      for (const auto& s : result->per_level) row.push_back(s.error_mean);
      const IqUpdateMetrics& m = last_metrics;
      for (double v :
           {m.critic_loss, m.expert_term, m.value_term, m.chi2_term,
            m.actor_loss, m.entropy, m.q_expert, m.q_policy, m.reward_expert,
            m.reward_policy, run.last_train,
            secs > 0 ? (iq.updates() - updates_at_start) / secs : 0.0,
            updates_timed > 0 ? 1000.0 * update_cpu / updates_timed : 0.0})
        row.push_back(v);
      update_cpu = 0;
      updates_timed = 0;
      VTE_RETURN_IF_ERROR(csv->Append(row));
      if (config.save_eval_actors()) {
        VTE_RETURN_IF_ERROR(SaveActor(
            iq.actor(), out + "/actors/" + StepName("actor", run.step, ".pt")));
      }
      WriteCurves(out, spec.id, levels, demo_level_return);
    }

    // bookkeeping: atomic checkpoint (a .tmp folder renamed when complete)
    if (run.step % config.checkpoint_every() == 0 ||
        run.step == config.total_steps()) {
      TrainingCheckpoint c = CaptureRunState(run, rng, gen, *env, wall);
      c.set_episode_demo(demo);
      c.set_update_origin_step(origin_step);
      c.set_update_origin_count(origin_count);
      VTE_ASSIGN_OR_RETURN(
          const std::string final_dir,
          WriteOnlineCheckpoint(
              out, &c, [&](const std::string& p) { return iq.Save(p); }, buffer,
              config, config.keep_checkpoints()));
      VTE_RETURN_IF_ERROR(
          WriteMilestone(final_dir, out + "/milestone", c, run_files));
    }

    if (options.progress) {
      progress.Update(
          run.step,
          absl::StrFormat("error %.1f%% | train ep %.1f | Q exp %.3g "
                          "pol %.3g | %lld eps",
                          100.0 * run.last_eval, run.last_train,
                          last_metrics.q_expert, last_metrics.q_policy,
                          static_cast<long long>(run.episodes)));
    }
  }
  if (run.step >= config.total_steps()) {
    VTE_RETURN_IF_ERROR(SaveActor(iq.actor(), out + "/policy.pt"));
  }
  if (options.progress)
    progress.Finish(absl::StrFormat("error %.1f%%", 100.0 * run.last_eval));
  return absl::OkStatus();
}

}  // namespace vte
