// LOVE's loss on two ranks' shards of a batch (two threads, each with its
// own Gloo group on a local port) against one process on the whole batch:
// the shares of the loss terms add up to the global batch's terms, the
// averaged gradients are its gradient and BatchNorm's running statistics
// are its statistics. The shards are uneven and their rows of other lengths
// than their neighbours', so each statistic, count and noise draw that a
// shard got from its own rows only would show.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_util/free_port.h"
#include "tests/trainer/tiny_pipeline.h"
#include "vte/dist/all_reduce_with_grad.h"
#include "vte/dist/data_parallel.h"
#include "vte/dist/process_group.h"
#include "vte/models/love.h"
#include "vte/models/trajectory_batch.h"
#include "vte/nn/compute_threads.h"

namespace vte {
namespace {

constexpr double kTemperature = 0.7, kInfoCost = 0.4;
constexpr uint64_t kNoiseSeed = 5;
constexpr int kRows = 7;

v1::LoveConfig Config() {
  v1::LoveConfig c;
  c.set_hidden(16);
  c.set_num_skills(4);
  c.set_state_size(3);
  c.set_boundary_conv_layers(2);
  c.set_boundary_kernel(3);
  c.set_min_segment_length(2);
  c.set_kl_z_weight(0.1);
  c.set_kl_s_weight(0.1);
  c.set_kl_m_weight(0.2);
  c.set_vq_weight(1.0);
  c.set_skill_temperature(0.5);
  return c;
}

// What one rank (or the single process) computed.
struct Outcome {
  LoveLoss loss;     // terms: this rank's shares
  double total = 0;  // loss.total's value
  std::vector<at::Tensor> grads, buffers;
  std::string error;
};

Love FreshLove() {
  torch::manual_seed(3);
  Love love(testing::kObs, testing::kAct, Config());
  love->train();
  return love;
}

std::vector<TrajectoryView> Views(const TrajectoryDataset& ds, int begin,
                                  int end) {
  std::vector<TrajectoryView> v;
  for (int e = begin; e < end; ++e) {
    v.push_back({ds.EpisodeObservations(e), ds.EpisodeActions(e),
                 ds.episodes[e].length});
  }
  return v;
}

TrajectoryBatch Pack(const std::vector<TrajectoryView>& views) {
  v1::SequencePreprocessing pre;
  pre.set_time_stride(1);
  return PackTrajectories(views, testing::kObs, testing::kAct, pre);
}

void Record(Love& love, Outcome& out) {
  for (const auto& p : love->parameters())
    out.grads.push_back(p.grad().defined() ? p.grad().clone()
                                           : torch::zeros_like(p));
  for (const auto& b : love->buffers()) out.buffers.push_back(b.clone());
}

// Rank `rank` of 2 on its shard of `views`, with `love` made beforehand (the
// initialisation draws from torch's global generator, which the threads
// share).
void RunRank(int rank, int port, const std::vector<TrajectoryView>& views,
             Love love, Outcome& out) {
  DistributedOptions o;
  o.rank = rank;
  o.world_size = 2;
  o.master_port = port;
  o.timeout = std::chrono::seconds(30);
  auto group = ProcessGroup::Join(o, /*run_digest=*/1);
  if (!group.ok()) {
    out.error = group.status().ToString();
    return;
  }
  auto dp = DataParallel::Create(group->get(), *love);
  if (!dp.ok()) {
    out.error = dp.status().ToString();
    return;
  }
  const Shard mine = ShardOf(kRows, rank, 2);
  LoveShard shard;
  for (const TrajectoryView& v : views) shard.global_lengths.push_back(v.steps);
  shard.begin = mine.begin;
  shard.world_size = 2;
  shard.sum = SumOverRanksWithGrad(group->get());
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kNoiseSeed);
  const std::vector<TrajectoryView> rows(views.begin() + mine.begin,
                                         views.begin() + mine.end);
  out.loss = love->Loss(Pack(rows), kTemperature, kInfoCost, gen, &shard);
  out.total = out.loss.total.item<double>();
  if (auto s = (*dp)->Backward(out.loss.total * 2.0); !s.ok()) {
    out.error = s.ToString();
    return;
  }
  Record(love, out);
}

TEST(DistributedLoveTest, TwoShardsGiveTheGlobalBatchsLossGradientAndStats) {
  SetComputeThreads(1);
  const TrajectoryDataset ds = testing::TinyLevelsDataset();
  // rows of three levels and several lengths: shards of 4 and 3
  const std::vector<TrajectoryView> views = Views(ds, 20, 20 + kRows);

  Outcome one;
  {
    Love love = FreshLove();
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kNoiseSeed);
    one.loss = love->Loss(Pack(views), kTemperature, kInfoCost, gen);
    one.total = one.loss.total.item<double>();
    one.loss.total.backward();
    Record(love, one);
  }

  const int port = testing::FreePort();
  std::vector<Outcome> ranks(2);
  Love love0 = FreshLove(), love1 = FreshLove();
  std::thread r1([&] { RunRank(1, port, views, love1, ranks[1]); });
  RunRank(0, port, views, love0, ranks[0]);
  r1.join();
  ASSERT_EQ(ranks[0].error, "");
  ASSERT_EQ(ranks[1].error, "");

  // the shares of every term add up to the global batch's
  auto near = [](double a, double b) {
    return std::abs(a - b) <= 1e-5 * std::max(1.0, std::abs(b));
  };
  const LoveLoss &a = ranks[0].loss, &b = ranks[1].loss, &g = one.loss;
  EXPECT_TRUE(near(a.recon + b.recon, g.recon)) << a.recon + b.recon;
  EXPECT_TRUE(near(a.kl_z + b.kl_z, g.kl_z)) << a.kl_z + b.kl_z;
  EXPECT_TRUE(near(a.kl_s + b.kl_s, g.kl_s)) << a.kl_s + b.kl_s;
  EXPECT_TRUE(near(a.kl_m + b.kl_m, g.kl_m)) << a.kl_m + b.kl_m;
  EXPECT_TRUE(near(a.infocost + b.infocost, g.infocost))
      << a.infocost + b.infocost << " vs " << g.infocost;
  EXPECT_TRUE(near(a.vq + b.vq, g.vq)) << a.vq + b.vq;
  EXPECT_TRUE(near(a.segments + b.segments, g.segments));
  EXPECT_TRUE(near(ranks[0].total + ranks[1].total, one.total))
      << ranks[0].total + ranks[1].total << " vs " << one.total;
  EXPECT_GT(g.infocost, 0.0);
  EXPECT_GT(g.kl_m, 0.0);

  // every rank holds the global batch's gradient and running statistics
  for (const Outcome* r : {&ranks[0], &ranks[1]}) {
    ASSERT_EQ(r->grads.size(), one.grads.size());
    double worst = 0, scale = 0;
    for (size_t i = 0; i < one.grads.size(); ++i) {
      worst = std::max(worst,
                       (r->grads[i] - one.grads[i]).abs().max().item<double>());
      scale = std::max(scale, one.grads[i].abs().max().item<double>());
    }
    EXPECT_LT(worst, 1e-5 * scale) << "largest gradient " << scale;
    ASSERT_EQ(r->buffers.size(), one.buffers.size());
    for (size_t i = 0; i < one.buffers.size(); ++i)
      EXPECT_TRUE(torch::allclose(r->buffers[i], one.buffers[i], 1e-5, 1e-6))
          << "buffer " << i;
  }
}

}  // namespace
}  // namespace vte
