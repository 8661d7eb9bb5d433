// Golden data for the conformance test: the compiled-model facts of a
// reference MJCF model and its state along a seeded random-action run,
// stored as a small text file under tests/testdata/env/ so that clones
// without the reference models still check our shipped models against them.
//
// File format, one array per line: `<name> <count> <value> ...`, values
// printed with 17 significant digits (doubles round-trip exactly); lines
// starting with '#' are comments. The first array is `mujoco_version`
// (mj_version() of the build that wrote the file): compiled numbers and
// trajectories are only bit-comparable under the same MuJoCo version.
#ifndef VTE_TESTS_ENV_GOLDEN_DATA_H_
#define VTE_TESTS_ENV_GOLDEN_DATA_H_

#include <mujoco/mujoco.h>

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace vte::testing {

struct GoldenArray {
  std::string name;
  std::vector<double> values;
};

struct GoldenData {
  std::vector<GoldenArray> arrays;  // in file order

  // The array named `name`, or null.
  const GoldenArray* Find(absl::string_view name) const;
};

// The run every golden trajectory records.
inline constexpr uint64_t kGoldenSeed = 7;
inline constexpr int kGoldenSteps = 1000;         // control steps
inline constexpr int kGoldenSnapshotEvery = 100;  // qpos/qvel saved this often

// mujoco_version, then the sizes, options and per-element arrays our shipped
// models must share with the reference (dims, timestep, integrator, masses,
// inertias, body positions, joint ranges, damping, armature, stiffness,
// gears, ctrlranges, friction, geom sizes, qpos0).
GoldenData DescribeModel(const mjModel& m);

// Appends `frame_skip` and the trajectory from mj_makeData's initial state
// (qpos0, zero velocity) under actions drawn uniformly in each actuator's
// ctrlrange from Rng(kGoldenSeed): arrays "qpos@<t>" and "qvel@<t>" after
// control step t = kGoldenSnapshotEvery, 2 * kGoldenSnapshotEvery, ...,
// kGoldenSteps. Each control step is frame_skip x mj_step.
void AppendTrajectory(const mjModel& m, int frame_skip, GoldenData* out);

// DescribeModel plus AppendTrajectory.
GoldenData GoldenFor(const mjModel& m, int frame_skip);

// The file text: `header` (each line prefixed with "# ") then the arrays.
std::string FormatGolden(const GoldenData& data, absl::string_view header);

// InvalidArgument naming the line for a malformed file.
absl::StatusOr<GoldenData> ParseGolden(absl::string_view text);

// Where the reference models are: $VTE_SHARED_DIR/reference/mujoco-v4, else
// ../shared/reference/mujoco-v4 (present only where the reference is shared).
std::string ReferenceModelDir();

// "<model file stem>.golden.txt", the name under tests/testdata/env/.
std::string GoldenFileName(absl::string_view model_file);

}  // namespace vte::testing

#endif  // VTE_TESTS_ENV_GOLDEN_DATA_H_
