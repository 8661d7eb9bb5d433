#include "tests/env/golden_data.h"

#include <cstdlib>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "vte/env/mujoco_model.h"
#include "vte/util/random.h"

namespace vte::testing {
namespace {

void Add(GoldenData* d, std::string name, const mjtNum* values, int n) {
  d->arrays.push_back(
      {std::move(name), std::vector<double>(values, values + n)});
}

void AddScalar(GoldenData* d, std::string name, double value) {
  d->arrays.push_back({std::move(name), {value}});
}

}  // namespace

const GoldenArray* GoldenData::Find(absl::string_view name) const {
  for (const GoldenArray& a : arrays) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

GoldenData DescribeModel(const mjModel& m) {
  GoldenData d;
  AddScalar(&d, "mujoco_version", mj_version());
  AddScalar(&d, "nq", m.nq);
  AddScalar(&d, "nv", m.nv);
  AddScalar(&d, "nu", m.nu);
  AddScalar(&d, "nbody", m.nbody);
  AddScalar(&d, "njnt", m.njnt);
  AddScalar(&d, "ngeom", m.ngeom);
  AddScalar(&d, "timestep", m.opt.timestep);
  AddScalar(&d, "integrator", m.opt.integrator);
  AddScalar(&d, "solver", m.opt.solver);
  AddScalar(&d, "iterations", m.opt.iterations);
  Add(&d, "gravity", m.opt.gravity, 3);
  Add(&d, "body_mass", m.body_mass, m.nbody);
  Add(&d, "body_inertia", m.body_inertia, 3 * m.nbody);
  Add(&d, "body_pos", m.body_pos, 3 * m.nbody);
  Add(&d, "jnt_range", m.jnt_range, 2 * m.njnt);
  Add(&d, "dof_damping", m.dof_damping, m.nv);
  Add(&d, "dof_armature", m.dof_armature, m.nv);
  Add(&d, "jnt_stiffness", m.jnt_stiffness, m.njnt);
  Add(&d, "actuator_gear", m.actuator_gear, 6 * m.nu);
  Add(&d, "actuator_ctrlrange", m.actuator_ctrlrange, 2 * m.nu);
  Add(&d, "geom_friction", m.geom_friction, 3 * m.ngeom);
  Add(&d, "geom_size", m.geom_size, 3 * m.ngeom);
  Add(&d, "qpos0", m.qpos0, m.nq);
  return d;
}

void AppendTrajectory(const mjModel& m, int frame_skip, GoldenData* out) {
  AddScalar(out, "frame_skip", frame_skip);
  MjDataPtr d(mj_makeData(&m));
  Rng rng(kGoldenSeed);
  for (int t = 1; t <= kGoldenSteps; ++t) {
    for (int i = 0; i < m.nu; ++i) {
      d->ctrl[i] = rng.Uniform(m.actuator_ctrlrange[2 * i],
                               m.actuator_ctrlrange[2 * i + 1]);
    }
    for (int k = 0; k < frame_skip; ++k) mj_step(&m, d.get());
    if (t % kGoldenSnapshotEvery == 0) {
      Add(out, absl::StrCat("qpos@", t), d->qpos, m.nq);
      Add(out, absl::StrCat("qvel@", t), d->qvel, m.nv);
    }
  }
}

GoldenData GoldenFor(const mjModel& m, int frame_skip) {
  GoldenData d = DescribeModel(m);
  AppendTrajectory(m, frame_skip, &d);
  return d;
}

std::string FormatGolden(const GoldenData& data, absl::string_view header) {
  std::string out;
  for (absl::string_view line : absl::StrSplit(header, '\n')) {
    absl::StrAppend(&out, line.empty() ? "#" : absl::StrCat("# ", line), "\n");
  }
  for (const GoldenArray& a : data.arrays) {
    absl::StrAppend(&out, a.name, " ", a.values.size());
    for (double v : a.values)
      absl::StrAppend(&out, " ", absl::StrFormat("%.17g", v));
    out += "\n";
  }
  return out;
}

absl::StatusOr<GoldenData> ParseGolden(absl::string_view text) {
  GoldenData data;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<absl::string_view> fields =
        absl::StrSplit(line, ' ', absl::SkipEmpty());
    size_t count = 0;
    auto bad = [&](const std::string& why) {
      return absl::InvalidArgumentError(
          absl::StrCat("golden data line ", line_number, ": ", why));
    };
    if (fields.size() < 2 || !absl::SimpleAtoi(fields[1], &count)) {
      return bad("expected '<name> <count> <values>'");
    }
    if (fields.size() != count + 2) {
      return bad(absl::StrCat(fields[0], " declares ", count, " values, has ",
                              fields.size() - 2));
    }
    GoldenArray a{std::string(fields[0]), std::vector<double>(count)};
    for (size_t i = 0; i < count; ++i) {
      if (!absl::SimpleAtod(fields[i + 2], &a.values[i])) {
        return bad(absl::StrCat(a.name, "[", i, "] is not a number"));
      }
    }
    data.arrays.push_back(std::move(a));
  }
  return data;
}

std::string ReferenceModelDir() {
  const char* shared = std::getenv("VTE_SHARED_DIR");
  return std::string(shared ? shared : "../shared") + "/reference/mujoco-v4";
}

std::string GoldenFileName(absl::string_view model_file) {
  absl::string_view stem = model_file;
  absl::ConsumeSuffix(&stem, ".xml");
  return absl::StrCat(stem, ".golden.txt");
}

}  // namespace vte::testing
