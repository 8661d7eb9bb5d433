// vte-trainer dataset-info: validate a trajectory dataset and summarise it
// per level.
#include <iostream>

#include "absl/strings/str_format.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int DatasetInfo(const Args& args) {
  bool list_episodes = false;
  FlagSet flags;
  flags.Bool("episodes", &list_episodes,
             "also print one line per episode (level, split, length, return, "
             "seed, policy)");
  std::vector<std::string> positional;
  if (int rc = ParseCommandFlags("vte-trainer dataset-info",
                                 "<file.h5> [flags]", args, flags, &positional);
      rc >= 0) {
    return rc;
  }
  if (positional.size() != 1) {
    return Fail("dataset-info",
                absl::InvalidArgumentError("expected one dataset file"));
  }
  auto ds = ReadDataset(positional[0]);
  if (!ds.ok()) return Fail("dataset-info", ds.status(), kExitFailed);
  std::cout << SummarizeDataset(*ds);
  if (list_episodes) {
    absl::PrintF("\n%7s %-16s %8s %7s %12s %12s  %s\n", "episode", "level",
                 "split", "length", "return", "seed", "policy");
    for (int i = 0; i < ds->num_episodes(); ++i) {
      const EpisodeInfo& e = ds->episodes[i];
      const bool known =
          e.level >= 0 &&
          e.level < static_cast<int>(ds->attrs.level_names.size());
      absl::PrintF("%7d %-16s %8s %7d %12.3f %12d  %s\n", i,
                   known ? ds->attrs.level_names[e.level] : "(unknown)",
                   e.split == 0 ? "train" : "held-out", e.length, e.ret, e.seed,
                   e.policy);
    }
  }
  return 0;
}

}  // namespace vte::trainer
