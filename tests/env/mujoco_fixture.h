// Test fixture that turns any MuJoCo warning or error into a test failure.
#ifndef VTE_TESTS_ENV_MUJOCO_FIXTURE_H_
#define VTE_TESTS_ENV_MUJOCO_FIXTURE_H_

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

namespace vte::testing {

class MujocoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    previous_warning_ = mju_user_warning;
    mju_user_warning = [](const char* msg) {
      ADD_FAILURE() << "MuJoCo warning: " << msg;
    };
  }
  void TearDown() override { mju_user_warning = previous_warning_; }

 private:
  void (*previous_warning_)(const char*) = nullptr;
};

}  // namespace vte::testing

#endif  // VTE_TESTS_ENV_MUJOCO_FIXTURE_H_
