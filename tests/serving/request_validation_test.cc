// Every malformed request gets its code and a message naming the field.
#include "vte/serving/request_validation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "tests/test_util/status_matchers.h"
#include "vte/serving/server_config.h"

namespace vte::serving {
namespace {

using ::vte::testing::IsOk;
using ::vte::testing::StatusIs;
using Code = absl::StatusCode;

v1::ModelManifest Manifest() {
  v1::ModelManifest m;
  m.set_obs_dim(3);
  m.set_act_dim(2);
  m.set_embedding_dim(4);
  m.add_level_names("low");
  m.add_level_names("high");
  return m;
}

v1::ServerLimits Limits() {
  v1::ServerLimits l = WithDefaults({}).limits();
  l.set_max_steps_per_trajectory(10);
  l.set_max_trajectories_per_call(3);
  l.set_max_states_per_call(5);
  l.set_max_total_steps_per_call(25);
  return l;
}

void AddTrajectory(google::protobuf::RepeatedPtrField<v1::Trajectory>* ts,
                   int steps, int obs = 3, int act = 2) {
  v1::Trajectory* t = ts->Add();
  t->set_steps(steps);
  for (int i = 0; i < steps * obs; ++i) t->add_observations(0.1f * i);
  for (int i = 0; i < steps * act; ++i) t->add_actions(-0.1f * i);
}

absl::Status Check(
    const google::protobuf::RepeatedPtrField<v1::Trajectory>& ts) {
  std::vector<TrajectoryInput> views;
  return ValidateTrajectories(ts, Manifest(), Limits(), "trajectories", &views);
}

TEST(ValidateTrajectoriesTest, AcceptsGoodTrajectoriesAndPointsIntoThem) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 2);
  AddTrajectory(&ts, 10);
  std::vector<TrajectoryInput> views;
  ASSERT_THAT(
      ValidateTrajectories(ts, Manifest(), Limits(), "trajectories", &views),
      IsOk());
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[1].steps, 10);
  EXPECT_EQ(views[1].obs.data(), ts[1].observations().data());
  EXPECT_EQ(views[1].act.size(), 20u);
}

TEST(ValidateTrajectoriesTest, RefusesEmptyList) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  EXPECT_THAT(Check(ts),
              StatusIs(Code::kInvalidArgument, "trajectories: empty"));
}

TEST(ValidateTrajectoriesTest, RefusesTrajectoryWithoutSteps) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 1);
  AddTrajectory(&ts, 0);
  EXPECT_THAT(Check(ts),
              StatusIs(Code::kInvalidArgument, "trajectories[1].steps: 0"));
}

TEST(ValidateTrajectoriesTest, RefusesNegativeSteps) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 1);
  ts[0].set_steps(-4);
  EXPECT_THAT(Check(ts),
              StatusIs(Code::kInvalidArgument, "trajectories[0].steps: -4"));
}

TEST(ValidateTrajectoriesTest, OverLongTrajectoryIsOverTheLimit) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 11);
  EXPECT_THAT(Check(ts),
              StatusIs(Code::kResourceExhausted,
                       "trajectories[0].steps: 11 exceeds the server limit "
                       "max_steps_per_trajectory (10)"));
}

TEST(ValidateTrajectoriesTest, TooManyTrajectoriesOrStepsPerCall) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  for (int i = 0; i < 4; ++i) AddTrajectory(&ts, 1);
  EXPECT_THAT(Check(ts), StatusIs(Code::kResourceExhausted,
                                  "max_trajectories_per_call (3)"));
  google::protobuf::RepeatedPtrField<v1::Trajectory> long_ones;
  for (int i = 0; i < 3; ++i) AddTrajectory(&long_ones, 9);
  EXPECT_THAT(Check(long_ones),
              StatusIs(Code::kResourceExhausted, "max_total_steps_per_call"));
}

TEST(ValidateTrajectoriesTest, WrongObservationOrActionSize) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 2, /*obs=*/4);
  EXPECT_THAT(Check(ts),
              StatusIs(Code::kInvalidArgument,
                       "trajectories[0].observations: 8 values, expected steps "
                       "(2) x obs_dim (3) = 6"));
  google::protobuf::RepeatedPtrField<v1::Trajectory> acts;
  AddTrajectory(&acts, 2, 3, /*act=*/1);
  EXPECT_THAT(Check(acts),
              StatusIs(Code::kInvalidArgument,
                       "trajectories[0].actions: 2 values, expected steps (2) "
                       "x act_dim (2) = 4"));
}

TEST(ValidateTrajectoriesTest, NanAndInfinityAreLocated) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 3);
  AddTrajectory(&ts, 3);
  ts[1].set_observations(7, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(
      Check(ts),
      StatusIs(Code::kInvalidArgument,
               "trajectories[1].observations[7]: NaN (step 2, dimension 1)"));
  ts[1].set_observations(7, 0.0f);
  ts[0].set_actions(1, -std::numeric_limits<float>::infinity());
  EXPECT_THAT(
      Check(ts),
      StatusIs(Code::kInvalidArgument,
               "trajectories[0].actions[1]: -infinity (step 0, dimension 1)"));
}

TEST(ValidateTrajectoriesTest, GcpcNeedsEachStepsRewardOthersIgnoreThem) {
  google::protobuf::RepeatedPtrField<v1::Trajectory> ts;
  AddTrajectory(&ts, 3);
  std::vector<TrajectoryInput> views;
  v1::ModelManifest gcpc = Manifest();
  gcpc.set_encoder(v1::ModelManifest::GCPC);
  EXPECT_THAT(
      ValidateTrajectories(ts, gcpc, Limits(), "trajectories", &views),
      StatusIs(Code::kInvalidArgument,
               "trajectories[0].rewards: 0 values, expected steps (3)"));
  ts[0].add_rewards(1.0f);
  ts[0].add_rewards(2.0f);
  EXPECT_THAT(
      ValidateTrajectories(ts, gcpc, Limits(), "trajectories", &views),
      StatusIs(Code::kInvalidArgument, "trajectories[0].rewards: 2 values"));
  ts[0].add_rewards(std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(
      ValidateTrajectories(ts, gcpc, Limits(), "trajectories", &views),
      StatusIs(Code::kInvalidArgument, "trajectories[0].rewards[2]: NaN"));
  ts[0].set_rewards(2, 3.0f);
  ASSERT_THAT(ValidateTrajectories(ts, gcpc, Limits(), "trajectories", &views),
              IsOk());
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0].rewards.data(), ts[0].rewards().data());
  EXPECT_EQ(views[0].rewards.size(), 3u);
  // GCPC-NR and VTE: rewards are neither needed nor checked nor passed on
  ts[0].set_rewards(2, std::numeric_limits<float>::infinity());
  for (auto encoder : {v1::ModelManifest::GCPC_NR, v1::ModelManifest::VTE}) {
    v1::ModelManifest m = Manifest();
    m.set_encoder(encoder);
    ASSERT_THAT(ValidateTrajectories(ts, m, Limits(), "trajectories", &views),
                IsOk());
    EXPECT_TRUE(views[0].rewards.empty());
  }
}

TEST(ValidateEmbeddingsTest, CountValuesAndFiniteness) {
  v1::EmbeddingList e;
  EXPECT_THAT(ValidateEmbeddings(e, Manifest(), Limits(), "embeddings"),
              StatusIs(Code::kInvalidArgument, "embeddings.count: 0"));
  e.set_count(2);
  for (int i = 0; i < 7; ++i) e.add_values(1.0f);
  EXPECT_THAT(ValidateEmbeddings(e, Manifest(), Limits(), "embeddings"),
              StatusIs(Code::kInvalidArgument,
                       "embeddings.values: 7 values, expected count (2) x "
                       "embedding_dim (4)"));
  e.add_values(std::numeric_limits<float>::infinity());
  EXPECT_THAT(
      ValidateEmbeddings(e, Manifest(), Limits(), "embeddings"),
      StatusIs(Code::kInvalidArgument, "embeddings.values[7]: +infinity"));
  e.set_values(7, 0.5f);
  EXPECT_THAT(ValidateEmbeddings(e, Manifest(), Limits(), "embeddings"),
              IsOk());
  e.set_count(6);
  EXPECT_THAT(ValidateEmbeddings(e, Manifest(), Limits(), "embeddings"),
              StatusIs(Code::kResourceExhausted, "max_states_per_call (5)"));
}

v1::ActRequest ActRequest(int n, int embeddings) {
  v1::ActRequest r;
  r.set_num_states(n);
  for (int i = 0; i < n * 3; ++i) r.add_states(0.01f * i);
  for (int i = 0; i < embeddings * 4; ++i) r.add_embeddings(0.2f);
  return r;
}

TEST(ValidateActRequestTest, PerStateOrBroadcastEmbeddings) {
  bool broadcast = true;
  EXPECT_THAT(
      ValidateActRequest(ActRequest(2, 2), Manifest(), Limits(), &broadcast),
      IsOk());
  EXPECT_FALSE(broadcast);
  EXPECT_THAT(
      ValidateActRequest(ActRequest(2, 1), Manifest(), Limits(), &broadcast),
      IsOk());
  EXPECT_TRUE(broadcast);
}

TEST(ValidateActRequestTest, EveryMalformedField) {
  bool broadcast = false;
  EXPECT_THAT(
      ValidateActRequest(ActRequest(0, 0), Manifest(), Limits(), &broadcast),
      StatusIs(Code::kInvalidArgument, "num_states: 0"));
  EXPECT_THAT(
      ValidateActRequest(ActRequest(6, 6), Manifest(), Limits(), &broadcast),
      StatusIs(Code::kResourceExhausted, "num_states: 6 exceeds"));
  v1::ActRequest r = ActRequest(2, 2);
  r.add_states(1.0f);
  EXPECT_THAT(
      ValidateActRequest(r, Manifest(), Limits(), &broadcast),
      StatusIs(Code::kInvalidArgument,
               "states: 7 values, expected num_states (2) x obs_dim (3) = 6"));
  EXPECT_THAT(
      ValidateActRequest(ActRequest(3, 2), Manifest(), Limits(), &broadcast),
      StatusIs(Code::kInvalidArgument,
               "embeddings: 8 values, expected num_states (3)"));
  r = ActRequest(2, 2);
  r.set_states(4, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(ValidateActRequest(r, Manifest(), Limits(), &broadcast),
              StatusIs(Code::kInvalidArgument,
                       "states[4]: NaN (state 1, dimension 1)"));
  r = ActRequest(2, 1);
  r.set_embeddings(3, std::numeric_limits<float>::infinity());
  EXPECT_THAT(ValidateActRequest(r, Manifest(), Limits(), &broadcast),
              StatusIs(Code::kInvalidArgument, "embeddings[3]: +infinity"));
}

TEST(ValidateModelSpecTest, NameRequiredVersionNonNegative) {
  v1::ModelSpec spec;
  EXPECT_THAT(ValidateModelSpec(spec),
              StatusIs(Code::kInvalidArgument, "model_spec.name"));
  spec.set_name("hopper");
  EXPECT_THAT(ValidateModelSpec(spec), IsOk());
  spec.set_version(-1);
  EXPECT_THAT(ValidateModelSpec(spec),
              StatusIs(Code::kInvalidArgument, "model_spec.version"));
}

TEST(FirstNonFiniteTest, FindsTheFirst) {
  std::vector<float> v(100, 1.0f);
  EXPECT_EQ(FirstNonFinite(v), -1);
  v[70] = std::numeric_limits<float>::infinity();
  v[90] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(FirstNonFinite(v), 70);
}

}  // namespace
}  // namespace vte::serving
