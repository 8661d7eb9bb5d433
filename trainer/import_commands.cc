// vte-trainer import: foreign trajectory files (D4RL, Minari) into our
// dataset format, one level per input when named.
//   vte-trainer import --from d4rl low.hdf5 --level low
//       --from minari ~/.minari/datasets/x --level expert
//       --env_id Hopper-v4 --demos_per_level 10 --out data/mine.h5
// (one command line).
#include <filesystem>
#include <iostream>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/dataset_import.h"
#include "vte/env/tasks.h"
#include "vte/util/cli.h"

namespace vte::trainer {
namespace {

constexpr char kCommand[] = "import";

// Takes the ordered --from FORMAT PATH [--level NAME] groups out of `args`;
// the rest is left for the flag parser.
absl::StatusOr<std::vector<ImportSource>> TakeSources(Args* args) {
  std::vector<ImportSource> sources;
  Args rest;
  for (size_t i = 0; i < args->size(); ++i) {
    const std::string& a = (*args)[i];
    if (a == "--from") {
      if (i + 2 >= args->size()) {
        return absl::InvalidArgumentError("--from needs a format and a path");
      }
      ImportSource s;
      auto format = ParseForeignFormat((*args)[i + 1]);
      if (!format.ok()) return format.status();
      s.format = *format;
      s.path = (*args)[i + 2];
      sources.push_back(s);
      i += 2;
    } else if (a == "--level") {
      if (sources.empty() || i + 1 >= args->size()) {
        return absl::InvalidArgumentError(
            "--level NAME names the input of the --from before it");
      }
      sources.back().level = (*args)[++i];
    } else {
      rest.push_back(a);
    }
  }
  *args = rest;
  return sources;
}

}  // namespace

int Import(const Args& args) {
  Args rest = args;
  auto sources = TakeSources(&rest);
  if (!sources.ok()) return Fail(kCommand, sources.status());
  std::string env_id, out;
  int64_t demos = 0;
  FlagSet flags;
  flags.String("env_id", &env_id,
               "the task: a registered id or alias, or custom/<name> for data "
               "without a simulator");
  flags.String("out", &out, "the dataset to write (must not exist)");
  flags.Int("demos_per_level", &demos,
            "hold out this many of each level's last episodes as "
            "demonstrations (split 1)");
  flags.Require("env_id", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer import",
          "--from d4rl|minari PATH [--level NAME] [--from ...] --env_id ID "
          "--out FILE [--demos_per_level N]",
          rest, flags);
      rc >= 0) {
    return rc;
  }
  auto task = DatasetTaskId(env_id);
  if (!task.ok()) return Fail(kCommand, Prefixed("--env_id: ", task.status()));
  if (std::filesystem::exists(out)) {
    return Fail(kCommand,
                absl::AlreadyExistsError(absl::StrCat(
                    "--out ", out, " exists; nothing was written")),
                kExitBadInput);
  }
  ImportOptions options;
  options.env_id = *task;
  options.demos_per_level = static_cast<int>(demos);
  options.creator =
      absl::StrCat("vte-trainer import ", absl::StrJoin(args, " "));
  auto ds = ImportTrajectories(*sources, options);
  if (!ds.ok()) return Fail(kCommand, ds.status());
  if (auto env = MakeEnv(*task); env.ok()) {
    const EnvSpec spec = (*env)->spec();
    if (spec.obs_dim != ds->attrs.obs_dim ||
        spec.act_dim != ds->attrs.act_dim) {
      return Fail(kCommand,
                  absl::InvalidArgumentError(absl::StrCat(
                      "--env_id ", *task, " has obs_dim ", spec.obs_dim,
                      " and act_dim ", spec.act_dim, "; the data has ",
                      ds->attrs.obs_dim, " and ", ds->attrs.act_dim)));
    }
  }
  if (auto s = WriteDataset(out, *ds); !s.ok())
    return Fail(kCommand, s, kExitFailed);
  std::cout << "wrote " << out << "\n" << SummarizeDataset(*ds);
  return 0;
}

}  // namespace vte::trainer
