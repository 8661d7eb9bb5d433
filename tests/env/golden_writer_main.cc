// env_golden_writer: writes tests/testdata/env/<model>.golden.txt from the
// Gymnasium v4 reference models, for every registered task (or --envs).
// Run it once when a task or a reference model changes, from the source
// root:
//
//   build/tests/env/env_golden_writer --out_dir=tests/testdata/env
//
// Exit status 0 on success, 1 when a model cannot be read or a file cannot
// be written, 2 for bad flags.
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "tests/env/golden_data.h"
#include "vte/env/mujoco_model.h"
#include "vte/env/tasks.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"

namespace vte::testing {
namespace {

absl::Status WriteOne(const std::string& env, const std::string& reference_dir,
                      const std::string& out_dir) {
  auto task = TaskFor(env);
  if (!task.ok()) return task.status();
  const std::string ref_path = reference_dir + "/" + task->model_file;
  auto model = LoadModelFromFile(ref_path);
  if (!model.ok()) return model.status();
  const GoldenData golden = GoldenFor(**model, task->frame_skip);
  const std::string header = absl::StrCat(
      "Golden data for ", task->spec.id, ": Gymnasium's reference model ",
      task->model_file, " compiled by MuJoCo ", mj_versionString(),
      ", then its qpos/qvel every ", kGoldenSnapshotEvery, " of ", kGoldenSteps,
      " control steps\n(frame_skip x mj_step from qpos0) under ",
      "actions uniform in the ctrlrange, seed ", kGoldenSeed,
      ". Written by env_golden_writer (tests/env/golden_writer_main.cc);\n"
      "tests/env/conformance_test.cc compares the shipped model with it. "
      "Do not edit.");
  const std::string path =
      absl::StrCat(out_dir, "/", GoldenFileName(task->model_file));
  if (absl::Status s = WriteFileAtomically(path, FormatGolden(golden, header));
      !s.ok()) {
    return s;
  }
  std::printf("%s: %s\n", task->spec.id.c_str(), path.c_str());
  return absl::OkStatus();
}

int Main(int argc, char** argv) {
  std::string reference_dir = ReferenceModelDir();
  std::string out_dir = "tests/testdata/env";
  std::string envs;
  FlagSet flags;
  flags.String("reference_dir", &reference_dir,
               "folder with the reference MJCF files");
  flags.String("out_dir", &out_dir, "folder the golden files go to");
  flags.String("envs", &envs, "comma-separated ids; empty = every task");
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc = ParseCommandFlags("env_golden_writer", "[--flag=value ...]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  std::vector<std::string> ids = EnvIds();
  if (!envs.empty()) ids = absl::StrSplit(envs, ',', absl::SkipEmpty());
  for (const std::string& id : ids) {
    if (absl::Status s = WriteOne(id, reference_dir, out_dir); !s.ok()) {
      std::fprintf(stderr, "env_golden_writer: %s\n", s.ToString().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace vte::testing

int main(int argc, char** argv) { return vte::testing::Main(argc, argv); }
