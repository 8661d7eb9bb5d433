// Our shipped MJCF files against the Gymnasium v4 reference models in
// ../shared/reference/mujoco-v4: same compiled model, same trajectory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "tests/env/mujoco_fixture.h"
#include "vte/env/mujoco_model.h"
#include "vte/env/tasks.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte {
namespace {

std::string ReferenceDir() {
  const char* shared = std::getenv("VTE_SHARED_DIR");
  return std::string(shared ? shared : "../shared") + "/reference/mujoco-v4";
}

struct Case {
  const char* env;
  const char* file;
};

class ConformanceTest : public testing::MujocoTest,
                        public ::testing::WithParamInterface<Case> {};

void ExpectArraysEqual(const mjtNum* a, const mjtNum* b, int n,
                       const char* what) {
  for (int i = 0; i < n; ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}

TEST_P(ConformanceTest, CompiledModelAndTrajectoryMatchReference) {
  const std::string ref_path = ReferenceDir() + "/" + GetParam().file;
  if (!FileExists(ref_path)) {
    GTEST_SKIP() << "reference model " << ref_path
                 << " not found (../shared is only present in CI); skipping";
  }
  auto task = TaskFor(GetParam().env);
  ASSERT_TRUE(task.ok()) << task.status();
  auto xml = EmbeddedModelXml(task->model_file);
  ASSERT_TRUE(xml.ok()) << xml.status();
  auto ours = LoadModelFromXml(task->model_file, *xml);
  auto ref = LoadModelFromFile(ref_path);
  ASSERT_TRUE(ours.ok()) << ours.status();
  ASSERT_TRUE(ref.ok()) << ref.status();
  const mjModel* a = ours->get();
  const mjModel* b = ref->get();

  ASSERT_EQ(a->nq, b->nq);
  ASSERT_EQ(a->nv, b->nv);
  ASSERT_EQ(a->nu, b->nu);
  ASSERT_EQ(a->nbody, b->nbody);
  ASSERT_EQ(a->njnt, b->njnt);
  ASSERT_EQ(a->ngeom, b->ngeom);
  EXPECT_EQ(a->opt.timestep, b->opt.timestep);
  EXPECT_EQ(a->opt.integrator, b->opt.integrator);
  ExpectArraysEqual(a->body_mass, b->body_mass, a->nbody, "body_mass");
  ExpectArraysEqual(a->body_inertia, b->body_inertia, 3 * a->nbody,
                    "body_inertia");
  ExpectArraysEqual(a->body_pos, b->body_pos, 3 * a->nbody, "body_pos");
  ExpectArraysEqual(a->jnt_range, b->jnt_range, 2 * a->njnt, "jnt_range");
  ExpectArraysEqual(a->dof_damping, b->dof_damping, a->nv, "dof_damping");
  ExpectArraysEqual(a->dof_armature, b->dof_armature, a->nv, "dof_armature");
  ExpectArraysEqual(a->jnt_stiffness, b->jnt_stiffness, a->njnt,
                    "jnt_stiffness");
  ExpectArraysEqual(a->actuator_gear, b->actuator_gear, 6 * a->nu,
                    "actuator_gear");
  ExpectArraysEqual(a->actuator_ctrlrange, b->actuator_ctrlrange, 2 * a->nu,
                    "actuator_ctrlrange");
  ExpectArraysEqual(a->geom_friction, b->geom_friction, 3 * a->ngeom,
                    "geom_friction");
  ExpectArraysEqual(a->geom_size, b->geom_size, 3 * a->ngeom, "geom_size");
  ExpectArraysEqual(a->qpos0, b->qpos0, a->nq, "qpos0");

  // the same random action sequence for 1000 control steps
  MjDataPtr da(mj_makeData(a));
  MjDataPtr db(mj_makeData(b));
  Rng rng(7);
  for (int t = 0; t < 1000; ++t) {
    for (int i = 0; i < a->nu; ++i) {
      da->ctrl[i] = db->ctrl[i] = rng.Uniform(-1.0, 1.0);
    }
    for (int k = 0; k < task->frame_skip; ++k) {
      mj_step(a, da.get());
      mj_step(b, db.get());
    }
  }
  for (int i = 0; i < a->nq; ++i)
    ASSERT_EQ(da->qpos[i], db->qpos[i]) << "qpos " << i;
  for (int i = 0; i < a->nv; ++i)
    ASSERT_EQ(da->qvel[i], db->qvel[i]) << "qvel " << i;
  // and the bodies actually moved
  EXPECT_NE(da->qpos[0], a->qpos0[0]);
}

INSTANTIATE_TEST_SUITE_P(AllEnvs, ConformanceTest,
                         ::testing::Values(Case{"Hopper-v4", "hopper.xml"},
                                           Case{"Walker2d-v4", "walker2d.xml"},
                                           Case{"HalfCheetah-v4",
                                                "half_cheetah.xml"}),
                         [](const auto& info) {
                           std::string n = info.param.env;
                           return n.substr(0, n.find('-'));
                         });

}  // namespace
}  // namespace vte
