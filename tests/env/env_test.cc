// Gymnasium v4 semantics of the locomotion tasks and what every task shares
// (registry, seeding, state round trips, the vector env), checked against
// values computed here by hand from the raw MuJoCo state. Pusher and
// HumanoidStandup have their own files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tests/env/mujoco_fixture.h"
#include "vte/env/action_box.h"
#include "vte/env/tasks.h"
#include "vte/env/vector_env.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using EnvTest = testing::MujocoTest;

std::unique_ptr<MujocoEnv> Make(const char* id) {
  auto env = MakeEnv(id);
  EXPECT_TRUE(env.ok()) << env.status();
  return *std::move(env);
}

TEST_F(EnvTest, IdsAndAliasesResolve) {
  EXPECT_EQ(*CanonicalEnvId("hopper"), "Hopper-v4");
  EXPECT_EQ(*CanonicalEnvId("Walker2d-v4"), "Walker2d-v4");
  EXPECT_EQ(*CanonicalEnvId("HalfCheetah"), "HalfCheetah-v4");
  EXPECT_EQ(*CanonicalEnvId("halfcheetah"), "HalfCheetah-v4");
  EXPECT_EQ(*CanonicalEnvId("pusher"), "Pusher-v4");
  EXPECT_EQ(*CanonicalEnvId("Pusher-v4"), "Pusher-v4");
  EXPECT_EQ(*CanonicalEnvId("humanoidstandup"), "HumanoidStandup-v4");
  EXPECT_EQ(*CanonicalEnvId("HumanoidStandup-v4"), "HumanoidStandup-v4");
  EXPECT_EQ(EnvIds(), (std::vector<std::string>{"Hopper-v4", "Walker2d-v4",
                                                "HalfCheetah-v4", "Pusher-v4",
                                                "HumanoidStandup-v4"}));
  for (const std::string& id : EnvIds()) {
    auto task = TaskFor(id);
    ASSERT_TRUE(task.ok()) << task.status();
    EXPECT_EQ(task->spec.id, id);
    EXPECT_NE(task->rules, nullptr);
  }
  auto bad = CanonicalEnvId("Ant-v4");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("Ant-v4"));
}

TEST_F(EnvTest, SpecsMatchGymnasium) {
  auto h = Make("hopper");
  EXPECT_EQ(h->spec().obs_dim, 11);
  EXPECT_EQ(h->spec().act_dim, 3);
  EXPECT_DOUBLE_EQ(h->spec().dt, 0.008);
  auto w = Make("walker2d");
  EXPECT_EQ(w->spec().obs_dim, 17);
  EXPECT_EQ(w->spec().act_dim, 6);
  auto c = Make("halfcheetah");
  EXPECT_EQ(c->spec().obs_dim, 17);
  EXPECT_DOUBLE_EQ(c->spec().dt, 0.05);
  EXPECT_DOUBLE_EQ(c->model().opt.timestep * 5, c->spec().dt);
  EXPECT_NEAR(mj_getTotalmass(&c->model()), 14.0, 1e-9);
}

// Steps a copy of the env's mjData by hand and compares every reward term.
void ExpectRewardMatchesHandComputation(const char* id, int frame_skip,
                                        double ctrl_weight, double healthy) {
  auto env = Make(id);
  env->Reset(3);
  const mjModel& m = env->model();
  Rng rng(11);
  std::vector<double> a(env->spec().act_dim);
  for (int t = 0; t < 20; ++t) {
    for (double& x : a) x = rng.Uniform(-1.0, 1.0);
    MjDataPtr copy(mj_makeData(&m));
    mj_copyData(copy.get(), &m, &env->data());
    const double x0 = copy->qpos[0];
    for (int i = 0; i < m.nu; ++i) copy->ctrl[i] = a[i];
    for (int k = 0; k < frame_skip; ++k) mj_step(&m, copy.get());
    const double dt = m.opt.timestep * frame_skip;
    double sq = 0;
    for (double x : a) sq += x * x;
    const double expected =
        (copy->qpos[0] - x0) / dt + healthy - ctrl_weight * sq;

    auto r = env->Step(a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_NEAR(r->reward, expected, 1e-9) << id << " step " << t;
    EXPECT_NEAR(r->info.ctrl_cost, ctrl_weight * sq, 1e-12);
    EXPECT_NEAR(r->info.x_velocity, (copy->qpos[0] - x0) / dt, 1e-9);
    EXPECT_EQ(r->info.healthy, healthy);
    EXPECT_EQ(env->data().qpos[0], copy->qpos[0]);
    if (r->terminated) break;
  }
}

TEST_F(EnvTest, RewardTermsMatchHandComputation) {
  ExpectRewardMatchesHandComputation("hopper", 4, 1e-3, 1.0);
  ExpectRewardMatchesHandComputation("walker2d", 4, 1e-3, 1.0);
  ExpectRewardMatchesHandComputation("halfcheetah", 5, 0.1, 0.0);
}

TEST_F(EnvTest, ObservationIsQposWithoutXThenClippedQvel) {
  auto env = Make("hopper");
  env->Reset(0);
  const mjModel& m = env->model();
  std::vector<double> qpos(env->data().qpos, env->data().qpos + m.nq);
  std::vector<double> qvel(m.nv, 0.0);
  qvel[3] = 55.0;
  qvel[4] = -42.0;
  ASSERT_TRUE(env->SetState(qpos, qvel).ok());
  auto obs = env->observation();
  for (int i = 1; i < m.nq; ++i) EXPECT_EQ(obs[i - 1], qpos[i]);
  EXPECT_EQ(obs[m.nq - 1 + 3], 10.0);
  EXPECT_EQ(obs[m.nq - 1 + 4], -10.0);

  auto cheetah = Make("halfcheetah");
  cheetah->Reset(0);
  const mjModel& cm = cheetah->model();
  std::vector<double> cq(cheetah->data().qpos, cheetah->data().qpos + cm.nq);
  std::vector<double> cv(cm.nv, 0.0);
  cv[2] = 55.0;
  ASSERT_TRUE(cheetah->SetState(cq, cv).ok());
  EXPECT_EQ(cheetah->observation()[cm.nq - 1 + 2], 55.0);  // not clipped
}

TEST_F(EnvTest, ResetNoiseStaysInItsRange) {
  auto env = Make("hopper");
  const mjModel& m = env->model();
  for (uint64_t seed = 0; seed < 20; ++seed) {
    env->Reset(seed);
    for (int i = 0; i < m.nq; ++i) {
      EXPECT_LE(std::abs(env->data().qpos[i] - m.qpos0[i]), 5e-3);
    }
    for (int i = 0; i < m.nv; ++i)
      EXPECT_LE(std::abs(env->data().qvel[i]), 5e-3);
  }
  auto cheetah = Make("halfcheetah");
  const mjModel& cm = cheetah->model();
  double max_qvel = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    cheetah->Reset(seed);
    for (int i = 0; i < cm.nq; ++i) {
      EXPECT_LE(std::abs(cheetah->data().qpos[i] - cm.qpos0[i]), 0.1);
    }
    for (int i = 0; i < cm.nv; ++i) {
      max_qvel = std::max(max_qvel, std::abs(cheetah->data().qvel[i]));
    }
  }
  // 0.1 * N(0, 1): over 180 draws some exceed 0.1 (a uniform could not)
  EXPECT_GT(max_qvel, 0.1);
}

TEST_F(EnvTest, HopperPushedOverTerminatesAndStillPaysHealthyReward) {
  auto env = Make("hopper");
  env->Reset(0);
  const mjModel& m = env->model();
  std::vector<double> qpos(env->data().qpos, env->data().qpos + m.nq);
  std::vector<double> qvel(m.nv, 0.0);
  qpos[2] = 0.5;  // torso tilted past 0.2 rad
  ASSERT_TRUE(env->SetState(qpos, qvel).ok());
  auto r = env->Step(std::vector<double>(3, 0.0));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->terminated);
  EXPECT_FALSE(r->truncated);
  EXPECT_EQ(r->info.healthy, 1.0);
  // the episode is over
  auto again = env->Step(std::vector<double>(3, 0.0));
  EXPECT_EQ(again.status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(EnvTest, HopperTooLowTerminates) {
  auto env = Make("hopper");
  env->Reset(0);
  const mjModel& m = env->model();
  std::vector<double> qpos(env->data().qpos, env->data().qpos + m.nq);
  qpos[1] = 0.6;
  ASSERT_TRUE(env->SetState(qpos, std::vector<double>(m.nv, 0.0)).ok());
  auto r = env->Step(std::vector<double>(3, 0.0));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->terminated);
}

TEST_F(EnvTest, HopperStandingStillIsHealthy) {
  auto env = Make("hopper");
  env->Reset(0);
  auto r = env->Step(std::vector<double>(3, 0.0));
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->terminated);
}

TEST_F(EnvTest, WalkerTiltedTerminates) {
  auto env = Make("walker2d");
  env->Reset(0);
  const mjModel& m = env->model();
  std::vector<double> qpos(env->data().qpos, env->data().qpos + m.nq);
  qpos[2] = 1.2;
  ASSERT_TRUE(env->SetState(qpos, std::vector<double>(m.nv, 0.0)).ok());
  auto r = env->Step(std::vector<double>(6, 0.0));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->terminated);
}

TEST_F(EnvTest, HalfCheetahNeverTerminatesAndTruncatesAtTheTimeLimit) {
  auto env = Make("halfcheetah");
  env->Reset(5);
  Rng rng(5);
  std::vector<double> a(6);
  for (int t = 1; t <= 1000; ++t) {
    for (double& x : a) x = rng.Uniform(-1.0, 1.0);
    auto r = env->Step(a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->terminated);
    EXPECT_EQ(r->truncated, t == 1000) << t;
  }
  EXPECT_EQ(env->elapsed_steps(), 1000);
  EXPECT_EQ(env->Step(a).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

std::vector<double> Episode(MujocoEnv& env, uint64_t seed, int steps) {
  env.Reset(seed);
  Rng rng(seed + 100);
  std::vector<double> trace;
  std::vector<double> a(env.spec().act_dim);
  for (int t = 0; t < steps; ++t) {
    for (double& x : a) x = rng.Uniform(-1.0, 1.0);
    auto r = env.Step(a);
    if (!r.ok()) break;
    trace.insert(trace.end(), env.observation().begin(),
                 env.observation().end());
    trace.push_back(r->reward);
    if (r->terminated || r->truncated) break;
  }
  return trace;
}

TEST_F(EnvTest, SameSeedIsBitIdenticalDifferentSeedsDiffer) {
  for (const char* id :
       {"hopper", "walker2d", "halfcheetah", "pusher", "humanoidstandup"}) {
    auto a = Make(id);
    auto b = Make(id);
    const auto t1 = Episode(*a, 42, 200);
    const auto t2 = Episode(*b, 42, 200);
    const auto t3 = Episode(*a, 43, 200);
    EXPECT_EQ(t1, t2) << id;  // exact, bit for bit
    EXPECT_NE(t1, t3) << id;
  }
}

// Steps `env` with seeded random actions, recording observations and rewards.
std::vector<double> Continue(MujocoEnv& env, uint64_t action_seed, int steps) {
  Rng rng(action_seed);
  std::vector<double> trace;
  std::vector<double> a(env.spec().act_dim);
  for (int t = 0; t < steps; ++t) {
    for (double& x : a) x = rng.Uniform(-1.0, 1.0);
    auto r = env.Step(a);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) break;
    trace.insert(trace.end(), env.observation().begin(),
                 env.observation().end());
    trace.push_back(r->reward);
    if (r->terminated || r->truncated) break;
  }
  return trace;
}

TEST_F(EnvTest, SimStateContinuesEveryTaskBitExactly) {
  for (const std::string& id : EnvIds()) {
    auto env = Make(id.c_str());
    env->Reset(21);
    Continue(*env, 1, 10);
    const MujocoEnv::SimState state = env->GetSimState();
    ASSERT_EQ(state.observation.size(),
              static_cast<size_t>(env->spec().obs_dim));
    const std::vector<double> expected = Continue(*env, 2, 30);

    auto restored = Make(id.c_str());
    ASSERT_TRUE(restored->SetSimState(state).ok()) << id;
    EXPECT_EQ(Continue(*restored, 2, 30), expected) << id;
    if (id.find("Pusher") != std::string::npos ||
        id.find("HumanoidStandup") != std::string::npos) {
      continue;
    }
    // the locomotion observation is qpos and qvel: recomputing it is exact
    MujocoEnv::SimState without = state;
    without.observation.clear();
    auto recomputed = Make(id.c_str());
    ASSERT_TRUE(recomputed->SetSimState(without).ok()) << id;
    EXPECT_EQ(Continue(*recomputed, 2, 30), expected) << id;
  }
}

TEST_F(EnvTest, PusherAndHumanoidObservationsAreNotRecomputableFromTheState) {
  for (const char* id : {"pusher", "humanoidstandup"}) {
    auto env = Make(id);
    env->Reset(4);
    Continue(*env, 3, 10);
    MujocoEnv::SimState state = env->GetSimState();
    state.observation.clear();
    auto recomputed = Make(id);
    ASSERT_TRUE(recomputed->SetSimState(state).ok());
    EXPECT_NE(std::vector<double>(recomputed->observation().begin(),
                                  recomputed->observation().end()),
              std::vector<double>(env->observation().begin(),
                                  env->observation().end()))
        << id << ": SimState must carry the observation";
  }
}

TEST_F(EnvTest, ActionBoxIsTheCtrlrangeOfEveryActuator) {
  const std::vector<std::pair<const char*, double>> bounds = {
      {"hopper", 1.0},
      {"walker2d", 1.0},
      {"halfcheetah", 1.0},
      {"pusher", 2.0},
      {"humanoidstandup", 0.4}};
  for (const auto& [id, bound] : bounds) {
    auto env = Make(id);
    const EnvSpec& spec = env->spec();
    ASSERT_EQ(spec.action_low.size(), static_cast<size_t>(spec.act_dim)) << id;
    for (int i = 0; i < spec.act_dim; ++i) {
      EXPECT_EQ(spec.action_low[i], -bound) << id << " " << i;
      EXPECT_EQ(spec.action_high[i], bound) << id << " " << i;
      EXPECT_EQ(env->model().actuator_ctrlrange[2 * i], -bound) << id;
    }
  }
}

TEST_F(EnvTest, ATaskWhoseBoxDisagreesWithTheModelIsRefused) {
  auto task = TaskFor("pusher");
  ASSERT_TRUE(task.ok());
  SetSymmetricActionBox(&task->spec, 1.0);
  auto model = SharedEmbeddedModel(task->model_file);
  ASSERT_TRUE(model.ok());
  auto env = MujocoEnv::Create(*task, *model);
  ASSERT_FALSE(env.ok());
  EXPECT_EQ(env.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(env.status().message(), HasSubstr("ctrlrange"));
}

TEST_F(EnvTest, UniformActionsFillTheBox) {
  auto env = Make("pusher");
  Rng rng(5);
  std::vector<double> a;
  double lo = 0, hi = 0;
  for (int k = 0; k < 200; ++k) {
    UniformAction(env->spec(), rng, &a);
    ASSERT_EQ(a.size(), 7u);
    for (double x : a) lo = std::min(lo, x), hi = std::max(hi, x);
  }
  EXPECT_GE(lo, -2.0);
  EXPECT_LE(hi, 2.0);
  EXPECT_LT(lo, -1.9);
  EXPECT_GT(hi, 1.9);
  // the unit box draws what rng.Uniform(-1, 1) draws
  Rng r1(8), r2(8);
  UniformAction(Make("hopper")->spec(), r1, &a);
  for (double x : a) EXPECT_EQ(x, r2.Uniform(-1.0, 1.0));
}

TEST_F(EnvTest, SimStateWithAWrongSizedObservationIsRefused) {
  auto env = Make("hopper");
  env->Reset(0);
  MujocoEnv::SimState state = env->GetSimState();
  state.observation.resize(3);
  EXPECT_EQ(env->SetSimState(state).code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(EnvTest, ResetWithoutSeedContinuesTheGenerator) {
  auto env = Make("hopper");
  env->Reset(9);
  std::vector<double> first(env->observation().begin(),
                            env->observation().end());
  env->Reset();
  std::vector<double> second(env->observation().begin(),
                             env->observation().end());
  EXPECT_NE(first, second);
  env->Reset(9);
  EXPECT_EQ(first, std::vector<double>(env->observation().begin(),
                                       env->observation().end()));
}

TEST_F(EnvTest, BadActionsAreRefusedAndLeaveTheStateAlone) {
  auto env = Make("hopper");
  env->Reset(1);
  const std::vector<double> before(env->observation().begin(),
                                   env->observation().end());
  auto wrong_size = env->Step(std::vector<double>(2, 0.0));
  EXPECT_EQ(wrong_size.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(wrong_size.status().message(),
              ::testing::HasSubstr("expected 3"));
  auto nan = env->Step({0.0, std::numeric_limits<double>::quiet_NaN(), 0.0});
  EXPECT_EQ(nan.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(nan.status().message(), ::testing::HasSubstr("action[1]"));
  auto inf = env->Step({std::numeric_limits<double>::infinity(), 0.0, 0.0});
  EXPECT_EQ(inf.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(before, std::vector<double>(env->observation().begin(),
                                        env->observation().end()));
  EXPECT_EQ(env->elapsed_steps(), 0);
  EXPECT_TRUE(env->Step({0.0, 0.0, 0.0}).ok());
}

TEST_F(EnvTest, StepBeforeResetIsRefused) {
  auto env = Make("walker2d");
  EXPECT_EQ(env->Step(std::vector<double>(6, 0.0)).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST_F(EnvTest, VectorEnvResetsFinishedSlotsWithFreshSeeds) {
  auto venv = VectorEnv::Create("hopper", 3);
  ASSERT_TRUE(venv.ok());
  (*venv)->Reset(100);
  EXPECT_EQ((*venv)->episode_seed(2), 102u);
  std::vector<VectorEnv::SlotStep> out;
  std::vector<double> actions(9, 1.0);  // full torque: the hopper falls soon
  int ended = 0;
  for (int t = 0; t < 1000 && ended == 0; ++t) {
    ASSERT_TRUE((*venv)->Step(actions, &out).ok());
    for (const auto& s : out) ended += s.episode_ended;
  }
  ASSERT_GT(ended, 0);
  for (int i = 0; i < 3; ++i) {
    if (out[i].episode_ended) {
      EXPECT_GE((*venv)->episode_seed(i), 103u);
      EXPECT_EQ((*venv)->env(i).elapsed_steps(), 0);
    }
  }
  EXPECT_FALSE((*venv)->Step(std::vector<double>(8, 0.0), &out).ok());
}

}  // namespace
}  // namespace vte
