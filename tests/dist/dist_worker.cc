// One rank of the distributed tests' scenarios (tests/dist/distributed_test.cc
// starts them as child processes):
//   allreduce  sums [rank + 1] x 4 and writes the result
//   digest     joins with --digest (a rank with another one is refused)
//   die        rank --die_rank exits at once after joining; the others
//              all-reduce and report the error
//   ddp        trains a small MLP for --steps Adam steps on a fixed global
//              batch of --rows rows, each rank on its shard (DataParallel),
//              and writes the final weights
// Writes "ok <numbers...>" or "error <message>" to --out; exit 0 / 1.
#include <torch/torch.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "vte/dist/data_parallel.h"
#include "vte/dist/distributed_options.h"
#include "vte/dist/process_group.h"
#include "vte/util/cli.h"

namespace {

int Report(const std::string& out, const std::string& line, int code) {
  std::ofstream(out) << line << "\n";
  return code;
}

std::string Numbers(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous().to(torch::kFloat64);
  const double* p = c.data_ptr<double>();
  std::vector<std::string> parts;
  for (int64_t i = 0; i < c.numel(); ++i) parts.push_back(absl::StrCat(p[i]));
  return absl::StrJoin(parts, " ");
}

// The ddp scenario's weights after training; every rank returns them.
absl::StatusOr<torch::Tensor> TrainMlp(vte::ProcessGroup* group, int rows,
                                       int steps) {
  // different initial weights per rank: DataParallel must broadcast rank 0's
  torch::manual_seed(1 + (group == nullptr ? 0 : group->rank()));
  torch::nn::Sequential mlp(torch::nn::Linear(6, 16), torch::nn::Tanh(),
                            torch::nn::Linear(16, 1));
  auto dp = vte::DataParallel::Create(group, *mlp);
  if (!dp.ok()) return dp.status();
  torch::optim::Adam opt(mlp->parameters(), torch::optim::AdamOptions(1e-2));
  auto gen = at::detail::createCPUGenerator(7);
  const torch::Tensor x = torch::randn({rows, 6}, gen);
  const torch::Tensor y = torch::randn({rows, 1}, gen);
  const vte::Shard s = vte::ShardOf(rows, (*dp)->rank(), (*dp)->world_size());
  for (int k = 0; k < steps; ++k) {
    opt.zero_grad();
    const torch::Tensor pred = mlp->forward(x.slice(0, s.begin, s.end));
    const torch::Tensor loss =
        torch::mse_loss(pred, y.slice(0, s.begin, s.end)) *
        vte::LossScale(s.size(), rows, (*dp)->world_size());
    if (auto st = (*dp)->Backward(loss); !st.ok()) return st;
    opt.step();
  }
  std::vector<torch::Tensor> flat;
  for (const auto& p : mlp->parameters()) flat.push_back(p.detach().flatten());
  return torch::cat(flat);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario, out;
  int64_t rank = -1, world = 0, port = 0, digest = 1, die_rank = 1, rows = 7,
          steps = 5;
  double timeout = 20;
  vte::FlagSet flags;
  flags.String("scenario", &scenario, "allreduce, digest, die or ddp");
  flags.String("out", &out, "result file");
  flags.Int("rank", &rank, "rank (-1: from the environment)");
  flags.Int("world_size", &world, "world size (0: from the environment)");
  flags.Int("master_port", &port, "store port (0: from the environment)");
  flags.Int("digest", &digest, "run digest");
  flags.Int("die_rank", &die_rank, "die: the rank that exits");
  flags.Int("rows", &rows, "ddp: global batch rows");
  flags.Int("steps", &steps, "ddp: optimiser steps");
  flags.Double("timeout", &timeout, "collective timeout, seconds");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (auto s = flags.Parse(args); !s.ok()) {
    std::cerr << s.message() << "\n";
    return 2;
  }
  torch::set_num_threads(1);
  vte::DistributedFlags f;
  if (rank >= 0) f.rank = rank;
  if (world > 0) f.world_size = world;
  if (port > 0) f.master_port = port;
  f.timeout_seconds = timeout;
  auto options = vte::ResolveDistributedOptions(f);
  if (!options.ok())
    return Report(out, "error " + std::string(options.status().message()), 1);
  auto group = vte::ProcessGroup::Join(*options, static_cast<uint64_t>(digest),
                                       std::chrono::milliseconds(200));
  if (!group.ok())
    return Report(out, "error " + std::string(group.status().message()), 1);
  if (scenario == "digest") return Report(out, "ok", 0);
  if (scenario == "die" && (*group)->rank() == die_rank) std::_Exit(3);
  if (scenario == "allreduce" || scenario == "die") {
    std::vector<at::Tensor> t = {torch::full({4}, (*group)->rank() + 1.0f)};
    if (auto s = (*group)->AllReduceSum(t); !s.ok())
      return Report(out, "error " + std::string(s.message()), 1);
    return Report(out, "ok " + Numbers(t[0]), 0);
  }
  if (scenario == "ddp") {
    auto w = TrainMlp((*options).distributed() ? group->get() : nullptr,
                      static_cast<int>(rows), static_cast<int>(steps));
    if (!w.ok())
      return Report(out, "error " + std::string(w.status().message()), 1);
    return Report(out, "ok " + Numbers(*w), 0);
  }
  return Report(out, "error unknown scenario " + scenario, 2);
}
