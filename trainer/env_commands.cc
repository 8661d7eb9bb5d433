// vte-trainer env-info.
#include <iostream>
#include <string>

#include "absl/strings/str_format.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/env/tasks.h"
#include "vte/util/cli.h"
#include "vte/util/random.h"

namespace vte::trainer {
namespace {

// "[lo, hi]^n" when every actuator shares one ctrlrange, else one range per
// actuator.
std::string ActionSpace(const mjModel& m) {
  const mjtNum* r = m.actuator_ctrlrange;
  bool shared = true;
  for (int i = 1; i < m.nu; ++i) {
    shared = shared && r[2 * i] == r[0] && r[2 * i + 1] == r[1];
  }
  if (shared && m.nu > 0) {
    return absl::StrFormat("[%g, %g]^%d", r[0], r[1], m.nu);
  }
  std::string out;
  for (int i = 0; i < m.nu; ++i) {
    absl::StrAppendFormat(&out, "%s[%g, %g]", i == 0 ? "" : " ", r[2 * i],
                          r[2 * i + 1]);
  }
  return out;
}

}  // namespace

int EnvInfo(const Args& args) {
  int64_t seed = 0;
  int steps = 1000;
  FlagSet flags;
  flags.Int("seed", &seed, "episode seed (reset noise and random actions)");
  flags.Int("steps", &steps, "maximum steps of the random-policy episode");
  std::vector<std::string> positional;
  if (int rc = ParseCommandFlags("vte-trainer env-info", "<env> [flags]", args,
                                 flags, &positional);
      rc >= 0) {
    return rc;
  }
  if (positional.size() != 1) {
    return Fail("env-info", absl::InvalidArgumentError(
                                "expected one environment id, e.g. Hopper-v4"));
  }
  auto env = MakeEnv(positional[0]);
  if (!env.ok()) return Fail("env-info", env.status(), kExitBadInput);
  const EnvSpec& spec = (*env)->spec();
  const mjModel& m = (*env)->model();
  absl::PrintF("%s: obs_dim %d, act_dim %d, dt %.3f s, time limit %d steps\n",
               spec.id, spec.obs_dim, spec.act_dim, spec.dt,
               spec.max_episode_steps);
  absl::PrintF(
      "  model: nq %d, nv %d, nu %d, timestep %.4f, total mass %.3f kg\n", m.nq,
      m.nv, m.nu, m.opt.timestep, mj_getTotalmass(&m));
  absl::PrintF("  action space: %s (the actuators' ctrlrange)\n",
               ActionSpace(m));

  Rng rng(static_cast<uint64_t>(seed) ^ 0x5eedULL);
  (*env)->Reset(static_cast<uint64_t>(seed));
  std::vector<double> action(spec.act_dim);
  double ret = 0.0;
  int t = 0;
  bool terminated = false;
  for (; t < steps; ++t) {
    // uniform in the action space
    for (int i = 0; i < spec.act_dim; ++i) {
      action[i] = rng.Uniform(m.actuator_ctrlrange[2 * i],
                              m.actuator_ctrlrange[2 * i + 1]);
    }
    auto r = (*env)->Step(action);
    if (!r.ok()) return Fail("env-info", r.status(), kExitFailed);
    ret += r->reward;
    if (r->terminated || r->truncated) {
      terminated = r->terminated;
      ++t;
      break;
    }
  }
  absl::PrintF("  random policy (seed %d): return %.2f over %d steps (%s)\n",
               seed, ret, t, terminated ? "terminated" : "not terminated");
  return 0;
}

}  // namespace vte::trainer
