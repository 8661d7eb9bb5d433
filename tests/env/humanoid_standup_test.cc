// HumanoidStandup-v4's Gymnasium semantics, checked against values computed
// here by hand from the raw MuJoCo state and the instance's generator.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "tests/env/mujoco_fixture.h"
#include "vte/env/tasks.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using HumanoidStandupTest = testing::MujocoTest;

// Offsets of the observation's parts (nq 24, nv 23, nbody 14).
constexpr int kQpos = 0, kQvel = 22, kCinert = 45, kCvel = 185,
              kQfrcActuator = 269, kCfrcExt = 292, kEnd = 376;

std::unique_ptr<MujocoEnv> MakeHumanoid() {
  auto env = MakeEnv("humanoidstandup");
  EXPECT_TRUE(env.ok()) << env.status();
  return *std::move(env);
}

std::vector<double> Part(absl::Span<const double> obs, int begin, int end) {
  return std::vector<double>(obs.begin() + begin, obs.begin() + end);
}

std::vector<double> Array(const mjtNum* a, int n) {
  return std::vector<double>(a, a + n);
}

double SumSquares(const double* a, size_t n) {
  double s = 0;
  for (size_t i = 0; i < n; ++i) s += a[i] * a[i];
  return s;
}

double SumSquares(const std::vector<double>& v) {
  return SumSquares(v.data(), v.size());
}

TEST_F(HumanoidStandupTest, SpecMatchesGymnasium) {
  auto env = MakeHumanoid();
  const mjModel& m = env->model();
  EXPECT_EQ(env->spec().id, "HumanoidStandup-v4");
  EXPECT_EQ(env->spec().obs_dim, 376);
  EXPECT_EQ(env->spec().act_dim, 17);
  EXPECT_EQ(env->spec().max_episode_steps, 1000);
  EXPECT_DOUBLE_EQ(env->spec().dt, 0.015);
  EXPECT_DOUBLE_EQ(m.opt.timestep * 5, env->spec().dt);
  EXPECT_EQ(m.opt.integrator, mjINT_RK4);
  EXPECT_EQ(m.opt.solver, mjSOL_PGS);
  ASSERT_EQ(m.nq, 24);
  ASSERT_EQ(m.nv, 23);
  ASSERT_EQ(m.nbody, 14);
  for (int i = 0; i < m.nu; ++i) {
    EXPECT_EQ(m.actuator_ctrlrange[2 * i], -0.4);
    EXPECT_EQ(m.actuator_ctrlrange[2 * i + 1], 0.4);
  }
}

TEST_F(HumanoidStandupTest, ResetNoiseIsUniformOnEveryQposAndQvelEntry) {
  auto env = MakeHumanoid();
  const mjModel& m = env->model();
  for (uint64_t seed = 0; seed < 10; ++seed) {
    env->Reset(seed);
    Rng rng(seed);
    std::vector<double> qpos(m.nq);
    for (int i = 0; i < m.nq; ++i)
      qpos[i] = m.qpos0[i] + rng.Uniform(-0.01, 0.01);
    const mjData& d = env->data();
    for (int i = 0; i < m.nq; ++i) {
      if (i >= 3 && i < 7) continue;
      EXPECT_EQ(d.qpos[i], qpos[i]) << "qpos " << i;
    }
    for (int i = 0; i < m.nv; ++i) {
      EXPECT_EQ(d.qvel[i], rng.Uniform(-0.01, 0.01)) << "qvel " << i;
    }
    // the noise moves all four quaternion entries; reset's mj_forward
    // normalises the quaternion in qpos
    const double norm = std::sqrt(qpos[3] * qpos[3] + qpos[4] * qpos[4] +
                                  qpos[5] * qpos[5] + qpos[6] * qpos[6]);
    EXPECT_NE(norm, 1.0);
    for (int i = 3; i < 7; ++i) {
      EXPECT_NEAR(d.qpos[i], qpos[i] / norm, 1e-15) << "qpos " << i;
    }
    EXPECT_NEAR(d.qpos[2], 0.105, 0.01);  // lying on the floor
  }
}

TEST_F(HumanoidStandupTest, ObservationLayoutAfterAStep) {
  auto env = MakeHumanoid();
  env->Reset(1);
  const mjModel& m = env->model();
  Rng rng(2);
  std::vector<double> a(17);
  for (int t = 0; t < 5; ++t) {
    for (double& x : a) x = rng.Uniform(-0.4, 0.4);
    ASSERT_TRUE(env->Step(a).ok());
  }
  const mjData& d = env->data();
  auto obs = env->observation();
  ASSERT_EQ(obs.size(), static_cast<size_t>(kEnd));
  EXPECT_EQ(Part(obs, kQpos, kQvel), Array(d.qpos + 2, m.nq - 2));
  EXPECT_EQ(Part(obs, kQvel, kCinert), Array(d.qvel, m.nv));
  EXPECT_EQ(Part(obs, kCinert, kCvel), Array(d.cinert, 10 * m.nbody));
  EXPECT_EQ(Part(obs, kCvel, kQfrcActuator), Array(d.cvel, 6 * m.nbody));
  EXPECT_EQ(Part(obs, kQfrcActuator, kCfrcExt), Array(d.qfrc_actuator, m.nv));
  EXPECT_EQ(Part(obs, kCfrcExt, kEnd), Array(d.cfrc_ext, 6 * m.nbody));
  // the body on the floor feels contact forces (mj_rnePostConstraint ran),
  // the free joint gets no actuator force, the world rows stay 0
  EXPECT_GT(SumSquares(Part(obs, kCfrcExt, kEnd)), 0.0);
  EXPECT_GT(SumSquares(Part(obs, kQfrcActuator, kCfrcExt)), 0.0);
  EXPECT_EQ(SumSquares(Part(obs, kQfrcActuator, kQfrcActuator + 6)), 0.0);
  EXPECT_EQ(SumSquares(Part(obs, kCinert, kCinert + 10)), 0.0);
  EXPECT_EQ(SumSquares(Part(obs, kCvel, kCvel + 6)), 0.0);
  EXPECT_EQ(SumSquares(Part(obs, kCfrcExt, kCfrcExt + 6)), 0.0);
}

TEST_F(HumanoidStandupTest, ObservationComesFromTheLastRungeKuttaStage) {
  auto env = MakeHumanoid();
  env->Reset(3);
  const mjModel& m = env->model();
  std::vector<double> a(17);
  Rng rng(3);
  for (double& x : a) x = rng.Uniform(-0.4, 0.4);
  // the step by hand: 5 x mj_step, mj_rnePostConstraint, no mj_forward
  MjDataPtr copy(mj_makeData(&m));
  mj_copyData(copy.get(), &m, &env->data());
  for (int i = 0; i < m.nu; ++i) copy->ctrl[i] = a[i];
  for (int k = 0; k < 5; ++k) mj_step(&m, copy.get());
  mj_rnePostConstraint(&m, copy.get());
  ASSERT_TRUE(env->Step(a).ok());
  auto obs = env->observation();
  EXPECT_EQ(Part(obs, kCvel, kQfrcActuator), Array(copy->cvel, 6 * m.nbody));
  EXPECT_EQ(Part(obs, kCfrcExt, kEnd), Array(copy->cfrc_ext, 6 * m.nbody));
  // recomputing from the returned qpos/qvel gives other numbers
  mj_forward(&m, copy.get());
  EXPECT_NE(Part(obs, kCvel, kQfrcActuator), Array(copy->cvel, 6 * m.nbody));
}

TEST_F(HumanoidStandupTest, ResetObservationHasNoContactOrActuatorForces) {
  auto env = MakeHumanoid();
  env->Reset(4);
  std::vector<double> a(17, 0.3);
  for (int t = 0; t < 20; ++t) ASSERT_TRUE(env->Step(a).ok());
  ASSERT_GT(SumSquares(Part(env->observation(), kCfrcExt, kEnd)), 0.0);
  env->Reset(5);
  auto obs = env->observation();
  EXPECT_EQ(SumSquares(Part(obs, kCfrcExt, kEnd)), 0.0);
  EXPECT_EQ(SumSquares(Part(obs, kQfrcActuator, kCfrcExt)), 0.0);
  EXPECT_GT(SumSquares(Part(obs, kCinert, kCvel)), 0.0);  // mj_forward ran
}

TEST_F(HumanoidStandupTest, RewardByHandUsesHeightOverModelTimestep) {
  auto env = MakeHumanoid();
  auto clamped = MakeHumanoid();
  env->Reset(6);
  clamped->Reset(6);
  const mjModel& m = env->model();
  Rng rng(6);
  std::vector<double> a(17), a_clamped(17);
  for (int t = 0; t < 20; ++t) {
    // half the entries beyond the ctrlrange: MuJoCo clamps them, the cost
    // does not
    for (int i = 0; i < 17; ++i) {
      a[i] = rng.Uniform(-1.0, 1.0);
      a_clamped[i] = std::clamp(a[i], -0.4, 0.4);
    }
    auto r = env->Step(a);
    ASSERT_TRUE(clamped->Step(a_clamped).ok());
    ASSERT_TRUE(r.ok()) << r.status();
    const mjData& d = env->data();
    const double uph = d.qpos[2] / 0.003;
    const double ctrl = 0.1 * SumSquares(a);
    const double impact =
        std::min(0.5e-6 * SumSquares(d.cfrc_ext, 6 * m.nbody), 10.0);
    EXPECT_NEAR(r->reward, uph - ctrl - impact + 1.0, 1e-9) << t;
    EXPECT_EQ(r->info.reward_linup, uph);
    EXPECT_NEAR(r->info.ctrl_cost, ctrl, 1e-12);
    EXPECT_NEAR(r->info.reward_impact, -impact, 1e-12);
    EXPECT_EQ(r->info.healthy, 1.0);
    EXPECT_FALSE(r->terminated);
    EXPECT_EQ(d.qpos[2], clamped->data().qpos[2]);
    EXPECT_GT(r->info.ctrl_cost, 0.1 * SumSquares(a_clamped));
  }
}

TEST_F(HumanoidStandupTest, ImpactCostIsCappedAtTen) {
  auto env = MakeHumanoid();
  env->Reset(7);
  const mjModel& m = env->model();
  // dropped onto the floor fast: large contact forces
  std::vector<double> qpos(env->data().qpos, env->data().qpos + m.nq);
  std::vector<double> qvel(m.nv, 0.0);
  qpos[2] = 0.2;
  qvel[2] = -10.0;
  ASSERT_TRUE(env->SetState(qpos, qvel).ok());
  auto r = env->Step(std::vector<double>(17, 0.0));
  ASSERT_TRUE(r.ok());
  const double raw = 0.5e-6 * SumSquares(env->data().cfrc_ext, 6 * m.nbody);
  ASSERT_GT(raw, 10.0);
  EXPECT_EQ(r->info.reward_impact, -10.0);
  EXPECT_NEAR(r->reward, env->data().qpos[2] / 0.003 - 10.0 + 1.0, 1e-9);
}

TEST_F(HumanoidStandupTest, NeverTerminatesAndTruncatesAtTheTimeLimit) {
  auto env = MakeHumanoid();
  env->Reset(8);
  Rng rng(8);
  std::vector<double> a(17);
  for (int t = 1; t <= 1000; ++t) {
    for (double& x : a) x = rng.Uniform(-0.4, 0.4);
    auto r = env->Step(a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->terminated);
    EXPECT_EQ(r->truncated, t == 1000) << t;
  }
  EXPECT_EQ(env->Step(a).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST_F(HumanoidStandupTest, BadActionsAreRefusedAndLeaveTheStateAlone) {
  auto env = MakeHumanoid();
  env->Reset(1);
  const std::vector<double> before(env->observation().begin(),
                                   env->observation().end());
  auto wrong_size = env->Step(std::vector<double>(18, 0.0));
  EXPECT_EQ(wrong_size.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(wrong_size.status().message(),
              ::testing::HasSubstr(
                  "HumanoidStandup-v4: action has 18 entries, expected 17"));
  std::vector<double> nan(17, 0.0);
  nan[16] = std::numeric_limits<double>::quiet_NaN();
  auto bad = env->Step(nan);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("action[16]"));
  EXPECT_EQ(before, std::vector<double>(env->observation().begin(),
                                        env->observation().end()));
  EXPECT_EQ(env->elapsed_steps(), 0);
  EXPECT_TRUE(env->Step(std::vector<double>(17, 0.0)).ok());
}

}  // namespace
}  // namespace vte
