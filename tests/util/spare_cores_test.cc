// SpareCores lends a core only when enabled and when fewer computations hold
// cores than it was given, runs the branch on another thread then, and
// passes on what either part threw.
#include "vte/util/spare_cores.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>

namespace vte {
namespace {

// The thread each part ran on.
struct Where {
  std::thread::id branch, rest;
};

Where RunBoth() {
  Where w;
  SpareCores::RunConcurrently([&] { w.branch = std::this_thread::get_id(); },
                              [&] { w.rest = std::this_thread::get_id(); });
  return w;
}

class SpareCoresTest : public ::testing::Test {
 protected:
  void TearDown() override { SpareCores::Enable(0); }
};

TEST_F(SpareCoresTest, OffByDefaultBothPartsRunOnTheCaller) {
  SpareCores::Busy worker;
  const Where w = RunBoth();
  EXPECT_EQ(w.branch, std::this_thread::get_id());
  EXPECT_EQ(w.rest, std::this_thread::get_id());
}

TEST_F(SpareCoresTest, ALoneComputationBorrowsTheIdleCore) {
  SpareCores::Enable(2);
  SpareCores::Busy worker;
  const Where w = RunBoth();
  EXPECT_NE(w.branch, std::this_thread::get_id());
  EXPECT_EQ(w.rest, std::this_thread::get_id());
  // the lease came back: the next call borrows again
  EXPECT_NE(RunBoth().branch, std::this_thread::get_id());
}

TEST_F(SpareCoresTest, NoCoreIsLentWhileEveryCoreIsBusy) {
  SpareCores::Enable(2);
  SpareCores::Busy worker, other_worker;
  const Where w = RunBoth();
  EXPECT_EQ(w.branch, std::this_thread::get_id());
  EXPECT_EQ(w.rest, std::this_thread::get_id());
}

TEST_F(SpareCoresTest, WhatEitherPartThrowsReachesTheCaller) {
  SpareCores::Enable(2);
  SpareCores::Busy worker;
  bool rest_ran = false;
  EXPECT_THROW(
      SpareCores::RunConcurrently([] { throw std::runtime_error("branch"); },
                                  [&] { rest_ran = true; }),
      std::runtime_error);
  EXPECT_TRUE(rest_ran);
  bool branch_ran = false;
  EXPECT_THROW(
      SpareCores::RunConcurrently([&] { branch_ran = true; },
                                  [] { throw std::invalid_argument("rest"); }),
      std::invalid_argument);
  EXPECT_TRUE(branch_ran);
  // and the leases were returned
  EXPECT_NE(RunBoth().branch, std::this_thread::get_id());
}

}  // namespace
}  // namespace vte
