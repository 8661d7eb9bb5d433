// Pusher-v4's Gymnasium semantics, checked against values computed here by
// hand from the raw MuJoCo state and the instance's generator.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "tests/env/mujoco_fixture.h"
#include "vte/env/tasks.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using PusherTest = testing::MujocoTest;

constexpr int kTips = 14, kObject = 17, kGoal = 20;  // offsets in the obs

std::unique_ptr<MujocoEnv> MakePusher() {
  auto env = MakeEnv("pusher");
  EXPECT_TRUE(env.ok()) << env.status();
  return *std::move(env);
}

std::vector<double> Copy(absl::Span<const double> s) {
  return std::vector<double>(s.begin(), s.end());
}

double Distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) +
                   (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

TEST_F(PusherTest, SpecMatchesGymnasium) {
  auto env = MakePusher();
  const mjModel& m = env->model();
  EXPECT_EQ(env->spec().id, "Pusher-v4");
  EXPECT_EQ(env->spec().obs_dim, 23);
  EXPECT_EQ(env->spec().act_dim, 7);
  EXPECT_EQ(env->spec().max_episode_steps, 100);
  EXPECT_DOUBLE_EQ(env->spec().dt, 0.05);
  EXPECT_DOUBLE_EQ(m.opt.timestep * 5, env->spec().dt);
  EXPECT_EQ(m.opt.integrator, mjINT_EULER);
  EXPECT_EQ(m.opt.gravity[2], 0.0);
  for (int i = 0; i < m.nu; ++i) {
    EXPECT_EQ(m.actuator_ctrlrange[2 * i], -2.0);
    EXPECT_EQ(m.actuator_ctrlrange[2 * i + 1], 2.0);
  }
}

TEST_F(PusherTest, ResetRedrawsTheObjectUntilItIsFarFromTheGoal) {
  auto env = MakePusher();
  const mjModel& m = env->model();
  int redraws = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    env->Reset(seed);
    // the draws by hand: c until |c| > 0.17, then qvel noise on all 11 dofs
    Rng rng(seed);
    double c0, c1;
    for (int draw = 0;; ++draw) {
      c0 = rng.Uniform(-0.3, 0.0);
      c1 = rng.Uniform(-0.2, 0.2);
      if (std::sqrt(c0 * c0 + c1 * c1) > 0.17) break;
      ++redraws;
    }
    std::vector<double> qvel(m.nv);
    for (double& v : qvel) v = rng.Uniform(-0.005, 0.005);
    const mjData& d = env->data();
    for (int i = 0; i < 7; ++i) EXPECT_EQ(d.qpos[i], 0.0) << "arm " << i;
    EXPECT_EQ(d.qpos[7], c0);  // obj_slidey takes the first draw
    EXPECT_EQ(d.qpos[8], c1);
    EXPECT_EQ(d.qpos[9], 0.0);
    EXPECT_EQ(d.qpos[10], 0.0);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(d.qvel[i], qvel[i]) << "qvel " << i;
    for (int i = 7; i < 11; ++i) EXPECT_EQ(d.qvel[i], 0.0) << "qvel " << i;

    auto obs = env->observation();
    EXPECT_NEAR(obs[kObject + 0], 0.45 + c1, 1e-12);
    EXPECT_NEAR(obs[kObject + 1], -0.05 + c0, 1e-12);
    EXPECT_NEAR(obs[kObject + 2], -0.275, 1e-12);
    EXPECT_NEAR(obs[kGoal + 0], 0.45, 1e-12);
    EXPECT_NEAR(obs[kGoal + 1], -0.05, 1e-12);
    EXPECT_NEAR(obs[kGoal + 2], -0.323, 1e-12);
    // the arm at its zero pose: the wrist origin
    EXPECT_NEAR(obs[kTips + 0], 0.821, 1e-12);
    EXPECT_NEAR(obs[kTips + 1], -0.6, 1e-12);
    EXPECT_NEAR(obs[kTips + 2], 0.0, 1e-12);
  }
  // about 38 % of the draws land within 0.17 of the goal: the loop ran
  EXPECT_GT(redraws, 0);
}

TEST_F(PusherTest, ObservationIsArmStateThenThreeBodyOrigins) {
  auto env = MakePusher();
  env->Reset(2);
  const mjModel& m = env->model();
  Rng rng(4);
  std::vector<double> a(7);
  for (int t = 0; t < 10; ++t) {
    for (double& x : a) x = rng.Uniform(-2.0, 2.0);
    ASSERT_TRUE(env->Step(a).ok());
  }
  const mjData& d = env->data();
  auto obs = env->observation();
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(obs[i], d.qpos[i]);
    EXPECT_EQ(obs[7 + i], d.qvel[i]);
  }
  const int offsets[] = {kTips, kObject, kGoal};
  const char* bodies[] = {"tips_arm", "object", "goal"};
  for (int b = 0; b < 3; ++b) {
    const int id = mj_name2id(&m, mjOBJ_BODY, bodies[b]);
    ASSERT_GE(id, 0) << bodies[b];
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(obs[offsets[b] + k], d.xpos[3 * id + k]) << bodies[b];
    }
  }
}

TEST_F(PusherTest, BodyPositionsLagTheJointsByOneSubstep) {
  auto env = MakePusher();
  env->Reset(5);
  const mjModel& m = env->model();
  const std::vector<double> a = {1.5, -1.0, 0.5, -2.0, 1.0, -0.5, 2.0};
  // the same step by hand, then the positions MuJoCo would report after a
  // fresh mj_forward
  MjDataPtr copy(mj_makeData(&m));
  mj_copyData(copy.get(), &m, &env->data());
  for (int i = 0; i < m.nu; ++i) copy->ctrl[i] = a[i];
  for (int k = 0; k < 5; ++k) mj_step(&m, copy.get());
  ASSERT_TRUE(env->Step(a).ok());
  auto obs = env->observation();
  for (int i = 0; i < 7; ++i) EXPECT_EQ(obs[i], copy->qpos[i]);
  const int tips = mj_name2id(&m, mjOBJ_BODY, "tips_arm");
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(obs[kTips + k], copy->xpos[3 * tips + k]);
  mj_forward(&m, copy.get());
  EXPECT_GT(Distance(obs.data() + kTips, copy->xpos + 3 * tips), 1e-6)
      << "the observation shows the kinematics of the last substep's start";
}

TEST_F(PusherTest, RewardIsComputedFromThePositionsBeforeTheStep) {
  auto env = MakePusher();
  auto twin = MakePusher();
  Rng rng(8);
  std::vector<double> a(7), flipped(7);
  env->Reset(3);
  twin->Reset(3);
  for (int t = 0; t < 30; ++t) {
    const std::vector<double> o = Copy(env->observation());
    for (int i = 0; i < 7; ++i) {
      a[i] = rng.Uniform(-2.0, 2.0);
      flipped[i] = -a[i];
    }
    double sq = 0;
    for (double x : a) sq += x * x;
    const double dist = -Distance(&o[kObject], &o[kGoal]);
    const double near = -Distance(&o[kObject], &o[kTips]);
    auto r = env->Step(a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_NEAR(r->reward, dist + 0.1 * -sq + 0.5 * near, 1e-12) << t;
    EXPECT_NEAR(r->info.reward_dist, dist, 1e-12);
    EXPECT_NEAR(r->info.reward_near, near, 1e-12);
    EXPECT_NEAR(r->info.ctrl_cost, 0.1 * sq, 1e-12);
    EXPECT_FALSE(r->terminated);
    if (t == 0) {
      // same state, same squared action, different action: the same reward
      // (the action only shows in the next step's), different next state
      auto rt = twin->Step(flipped);
      ASSERT_TRUE(rt.ok());
      EXPECT_EQ(rt->reward, r->reward);
      EXPECT_NE(Copy(twin->observation()), Copy(env->observation()));
    }
  }
}

TEST_F(PusherTest, ControlCostChargesTheRawActionWhilePhysicsClampsIt) {
  auto env = MakePusher();
  auto clamped = MakePusher();
  env->Reset(6);
  clamped->Reset(6);
  auto r = env->Step(std::vector<double>(7, 3.0));
  auto rc = clamped->Step(std::vector<double>(7, 2.0));
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(rc.ok());
  EXPECT_NEAR(r->info.ctrl_cost, 0.1 * 7 * 9.0, 1e-12);
  EXPECT_NEAR(rc->info.ctrl_cost, 0.1 * 7 * 4.0, 1e-12);
  EXPECT_EQ(Copy(env->observation()), Copy(clamped->observation()));
}

TEST_F(PusherTest, NeverTerminatesAndTruncatesAfter100Steps) {
  auto env = MakePusher();
  env->Reset(1);
  Rng rng(1);
  std::vector<double> a(7);
  for (int t = 1; t <= 100; ++t) {
    for (double& x : a) x = rng.Uniform(-2.0, 2.0);
    auto r = env->Step(a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->terminated);
    EXPECT_EQ(r->truncated, t == 100) << t;
  }
  EXPECT_EQ(env->Step(a).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST_F(PusherTest, BadActionsAreRefusedAndLeaveTheStateAlone) {
  auto env = MakePusher();
  env->Reset(1);
  const std::vector<double> before = Copy(env->observation());
  auto wrong_size = env->Step(std::vector<double>(6, 0.0));
  EXPECT_EQ(wrong_size.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(
      wrong_size.status().message(),
      ::testing::HasSubstr("Pusher-v4: action has 6 entries, expected 7"));
  std::vector<double> nan(7, 0.0);
  nan[4] = std::numeric_limits<double>::quiet_NaN();
  auto bad = env->Step(nan);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("action[4]"));
  EXPECT_EQ(before, Copy(env->observation()));
  EXPECT_EQ(env->elapsed_steps(), 0);
  EXPECT_TRUE(env->Step(std::vector<double>(7, 0.0)).ok());
}

}  // namespace
}  // namespace vte
