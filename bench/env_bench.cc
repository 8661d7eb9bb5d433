// Environment steps per second of MujocoEnv::Step versus a bare MuJoCo loop
// doing the same physics on the same compiled model, so that the cost of our
// wrapper (validation, reward terms, health check, observation copy,
// StatusOr) is measured rather than guessed, and set beside the 5 % limit.
//
// Both variants replay one pre-generated random action sequence, reset every
// episode that ends (terminated by the task's health check or truncated at the
// time limit), and run in alternating repetitions so that drift in machine
// load affects them alike. The figure reported is the median over
// repetitions.
//
// Time is the benchmark thread's CPU time by default, so that other jobs on a
// shared machine (which preempt us) do not count; --clock=wall measures
// elapsed time instead. On an idle machine the two agree.
//
//   env_bench [--envs=Hopper-v4,...,HumanoidStandup-v4] [--steps=20000]
//             [--reps=5] [--seed=1] [--clock=cpu|wall]
#include <mujoco/mujoco.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/types/span.h"
#include "vte/env/tasks.h"
#include "vte/util/cli.h"
#include "vte/util/random.h"

namespace vte {
namespace {

// The wrapper may cost at most this much extra time per step.
constexpr double kOverheadLimitPercent = 5.0;

struct Config {
  std::string envs = absl::StrJoin(EnvIds(), ",");
  int64_t steps = 20000;
  int reps = 5;
  int64_t seed = 1;
  int64_t warmup_steps = 2000;
  std::string clock = "cpu";
};

// Seconds on the thread's CPU clock or on the monotonic wall clock.
class Timer {
 public:
  explicit Timer(bool cpu)
      : id_(cpu ? CLOCK_THREAD_CPUTIME_ID : CLOCK_MONOTONIC) {
    start_ = Now();
  }
  double Seconds() const { return Now() - start_; }

 private:
  double Now() const {
    timespec ts;
    clock_gettime(id_, &ts);
    return static_cast<double>(ts.tv_sec) +
           1e-9 * static_cast<double>(ts.tv_nsec);
  }
  clockid_t id_;
  double start_ = 0.0;
};

// Control steps per second and episodes started, for one repetition.
struct RepResult {
  double steps_per_second = 0.0;
  int64_t episodes = 0;
};

// The work any Gymnasium-style wrapper must do: write ctrl, step the physics
// frame_skip times, compute cfrc_ext & co. (mj_rnePostConstraint), and reset
// (mj_resetData) when the task's health check or the time limit ends the
// episode. The health check is a few comparisons; it is kept here so both
// variants see the same distribution of episode lengths (a fallen, flailing
// body has a different contact load than a fresh one).
RepResult RunBare(const MujocoTask& task, const mjModel& m, mjData* d,
                  absl::Span<const double> actions, bool cpu_clock) {
  const int act_dim = task.spec.act_dim;
  const int64_t steps = static_cast<int64_t>(actions.size()) / act_dim;
  mj_resetData(&m, d);
  int64_t episodes = 1;
  int elapsed = 0;
  const Timer timer(cpu_clock);
  for (int64_t t = 0; t < steps; ++t) {
    const double* a = actions.data() + t * act_dim;
    std::copy(a, a + act_dim, d->ctrl);
    for (int k = 0; k < task.frame_skip; ++k) mj_step(&m, d);
    mj_rnePostConstraint(&m, d);
    ++elapsed;
    const bool terminated = task.rules->Terminated(m, *d);
    if (terminated || elapsed >= task.spec.max_episode_steps) {
      mj_resetData(&m, d);
      elapsed = 0;
      ++episodes;
    }
  }
  const double seconds = timer.Seconds();
  return {static_cast<double>(steps) / seconds, episodes};
}

absl::StatusOr<RepResult> RunOurs(MujocoEnv& env, uint64_t seed,
                                  absl::Span<const double> actions,
                                  bool cpu_clock) {
  const int act_dim = env.spec().act_dim;
  const int64_t steps = static_cast<int64_t>(actions.size()) / act_dim;
  env.Reset(seed);
  int64_t episodes = 1;
  const Timer timer(cpu_clock);
  for (int64_t t = 0; t < steps; ++t) {
    absl::StatusOr<StepResult> r =
        env.Step(actions.subspan(t * act_dim, act_dim));
    if (!r.ok()) return r.status();
    if (r->terminated || r->truncated) {
      env.Reset();
      ++episodes;
    }
  }
  const double seconds = timer.Seconds();
  return RepResult{static_cast<double>(steps) / seconds, episodes};
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct EnvFigures {
  std::string id;
  int frame_skip = 0;
  std::vector<double> bare;
  std::vector<double> ours;
  int64_t bare_episodes = 0;  // in the last repetition
  int64_t ours_episodes = 0;
};

absl::StatusOr<EnvFigures> BenchOne(const std::string& name,
                                    const Config& cfg) {
  absl::StatusOr<MujocoTask> task = TaskFor(name);
  if (!task.ok()) return task.status();
  absl::StatusOr<std::unique_ptr<MujocoEnv>> env = MakeEnv(name);
  if (!env.ok()) return env.status();
  const mjModel& model = (*env)->model();  // the shared compiled model
  MjDataPtr bare_data(mj_makeData(&model));
  if (bare_data == nullptr) return absl::InternalError("mj_makeData failed");

  // One action sequence for every repetition of both variants, uniform in
  // each actuator's ctrlrange (the action space).
  const int act_dim = task->spec.act_dim;
  Rng rng(static_cast<uint64_t>(cfg.seed));
  std::vector<double> actions(static_cast<size_t>(cfg.steps) * act_dim);
  for (size_t i = 0; i < actions.size(); ++i) {
    const mjtNum* range = model.actuator_ctrlrange + 2 * (i % act_dim);
    actions[i] = rng.Uniform(range[0], range[1]);
  }

  // Warm caches and the CPU's clock before timing anything.
  const absl::Span<const double> all(actions);
  const absl::Span<const double> warmup =
      all.subspan(0, std::min<size_t>(all.size(), cfg.warmup_steps * act_dim));
  const bool cpu = cfg.clock == "cpu";
  RunBare(*task, model, bare_data.get(), warmup, cpu);
  if (auto r = RunOurs(**env, cfg.seed, warmup, cpu); !r.ok()) {
    return r.status();
  }

  EnvFigures f;
  f.id = task->spec.id;
  f.frame_skip = task->frame_skip;
  for (int rep = 0; rep < cfg.reps; ++rep) {
    // Alternate which variant goes first so neither always runs on a
    // "warmer" or "colder" machine.
    for (int half = 0; half < 2; ++half) {
      if ((rep + half) % 2 == 0) {
        const RepResult r = RunBare(*task, model, bare_data.get(), all, cpu);
        f.bare.push_back(r.steps_per_second);
        f.bare_episodes = r.episodes;
      } else {
        absl::StatusOr<RepResult> r = RunOurs(**env, cfg.seed, all, cpu);
        if (!r.ok()) return r.status();
        f.ours.push_back(r->steps_per_second);
        f.ours_episodes = r->episodes;
      }
    }
  }
  return f;
}

std::string Rate(double steps_per_second) {
  return absl::StrFormat("%.0f", steps_per_second);
}

int Main(int argc, char** argv) {
  Config cfg;
  FlagSet flags;
  flags.String("envs", &cfg.envs, "comma-separated environment ids");
  flags.Int("steps", &cfg.steps, "control steps per repetition");
  flags.Int("reps", &cfg.reps, "repetitions of each variant (alternating)");
  flags.Int("seed", &cfg.seed, "seed of the action sequence and env resets");
  flags.Int("warmup_steps", &cfg.warmup_steps, "untimed steps before timing");
  flags.String("clock", &cfg.clock,
               "cpu (this thread's CPU time) or wall (elapsed time)");
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc =
          ParseCommandFlags("env_bench", "[--flag=value ...]", args, flags);
      rc >= 0) {
    return rc;
  }
  if (cfg.steps <= 0 || cfg.reps <= 0 || cfg.warmup_steps < 0) {
    std::fprintf(stderr, "env_bench: --steps and --reps must be positive\n");
    return 2;
  }
  if (cfg.clock != "cpu" && cfg.clock != "wall") {
    std::fprintf(stderr, "env_bench: --clock must be cpu or wall, not '%s'\n",
                 cfg.clock.c_str());
    return 2;
  }

  std::vector<EnvFigures> figures;
  for (absl::string_view name :
       absl::StrSplit(cfg.envs, ',', absl::SkipEmpty())) {
    absl::StatusOr<EnvFigures> f = BenchOne(std::string(name), cfg);
    if (!f.ok()) {
      std::fprintf(stderr, "env_bench: %s\n", f.status().ToString().c_str());
      return 1;
    }
    figures.push_back(*std::move(f));
  }

  std::printf(
      "MuJoCo %s; %lld steps x %d repetitions per variant, alternating; "
      "seed %lld; %s clock\n\n",
      mj_versionString(), static_cast<long long>(cfg.steps), cfg.reps,
      static_cast<long long>(cfg.seed),
      cfg.clock == "cpu" ? "thread CPU" : "wall");
  std::printf(
      "| Environment | frame_skip | bare steps/s (min-max) | "
      "MujocoEnv steps/s (min-max) | overhead | limit %.0f %% |\n",
      kOverheadLimitPercent);
  std::printf("|---|--:|--:|--:|--:|:-:|\n");
  for (const EnvFigures& f : figures) {
    const double bare = Median(f.bare);
    const double ours = Median(f.ours);
    const auto [bare_min, bare_max] =
        std::minmax_element(f.bare.begin(), f.bare.end());
    const auto [ours_min, ours_max] =
        std::minmax_element(f.ours.begin(), f.ours.end());
    // Extra time per step relative to the bare loop.
    const double overhead = 100.0 * (bare / ours - 1.0);
    std::printf("| %s | %d | %s (%s-%s) | %s (%s-%s) | %+.1f%% | %s |\n",
                f.id.c_str(), f.frame_skip, Rate(bare).c_str(),
                Rate(*bare_min).c_str(), Rate(*bare_max).c_str(),
                Rate(ours).c_str(), Rate(*ours_min).c_str(),
                Rate(*ours_max).c_str(), overhead,
                overhead <= kOverheadLimitPercent ? "within" : "OVER");
  }
  std::printf(
      "\nsteps/s: medians over repetitions; overhead = bare/ours - 1 (extra "
      "time per step).\nEpisodes per repetition (bare / ours): %s\n",
      absl::StrJoin(figures, ", ", [](std::string* out, const EnvFigures& f) {
        absl::StrAppend(out, f.id, " ", f.bare_episodes, " / ",
                        f.ours_episodes);
      }).c_str());
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) { return vte::Main(argc, argv); }
