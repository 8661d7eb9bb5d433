// Interoperability with h5py (what D4RL and Minari users read and write
// with): our files checked from Python, and h5py-written files read by us.
// Skips when no python3 with h5py and numpy is found.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "tests/data/dataset_fixture.h"
#include "vte/data/trajectory_dataset.h"

namespace vte {
namespace {

using data_testing::MakeDataset;
using ::testing::HasSubstr;

// A python3 that imports h5py and numpy: $VTE_PYTHON, python3 on PATH, then
// /usr/bin/python3 (a pyenv or venv python3 may lack Debian's python3-h5py).
const std::string& PythonWithH5py() {
  static const std::string python = [] {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("VTE_PYTHON")) candidates.push_back(env);
    candidates.push_back("python3");
    candidates.push_back("/usr/bin/python3");
    for (const std::string& c : candidates) {
      const std::string cmd =
          absl::StrCat(c, " -c 'import h5py, numpy' >/dev/null 2>&1");
      if (std::system(cmd.c_str()) == 0) return c;
    }
    return std::string();
  }();
  return python;
}

#define SKIP_WITHOUT_H5PY()                                            \
  if (PythonWithH5py().empty()) {                                      \
    GTEST_SKIP()                                                       \
        << "no python3 with h5py and numpy (tried $VTE_PYTHON, "       \
           "python3, /usr/bin/python3); apt-get install python3-h5py"; \
  }

std::string Quote(const std::string& s) { return absl::StrCat("'", s, "'"); }

// Runs `script` (saved to `script_path`) with `args`; returns the exit code
// and stores stdout + stderr in `output`.
int RunPython(const std::string& script, const std::string& script_path,
              const std::vector<std::string>& args, std::string* output) {
  std::ofstream(script_path) << script;
  std::vector<std::string> quoted;
  for (const std::string& a : args) quoted.push_back(Quote(a));
  const std::string cmd =
      absl::StrCat(PythonWithH5py(), " ", Quote(script_path), " ",
                   absl::StrJoin(quoted, " "), " 2>&1");
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return -1;
  char buf[4096];
  output->clear();
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0)
    output->append(buf, n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Checks a file of ours from h5py: attributes, dtypes, shapes, compression,
// episode tiling, and every episode's return recomputed from `rewards`.
constexpr char kCheckScript[] = R"py(
import sys
import h5py
import numpy as np

path, env_id, levels = sys.argv[1], sys.argv[2], sys.argv[3]
levels = levels.split(",") if levels else []

def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)

with h5py.File(path, "r") as f:
    a = f.attrs
    if a["format"] != "vte-trajectories":
        fail("format %r" % a["format"])
    if a["format_version"] != 1 or a["format_version"].dtype.kind != "i":
        fail("format_version %r" % a["format_version"])
    if a["env_id"] != env_id:
        fail("env_id %r" % a["env_id"])
    obs_dim, act_dim = int(a["obs_dim"]), int(a["act_dim"])
    if list(a["level_names"]) != levels:
        fail("level_names %r" % list(a["level_names"]))
    for k in ("creator", "git_commit", "created"):
        if not isinstance(a[k], str):
            fail("%s is %r, not str" % (k, type(a[k])))
    n = f["rewards"].shape[0]
    steps = {"observations": ("float32", (n, obs_dim)),
             "next_observations": ("float32", (n, obs_dim)),
             "actions": ("float32", (n, act_dim)),
             "rewards": ("float32", (n,)),
             "terminals": ("uint8", (n,)),
             "timeouts": ("uint8", (n,))}
    ep = f["episodes"]
    e = ep["start"].shape[0]
    table = {"start": ("int64", (e,)), "length": ("int64", (e,)),
             "return": ("float64", (e,)), "level": ("int32", (e,)),
             "split": ("uint8", (e,)), "seed": ("int64", (e,))}
    for group, specs in ((f, steps), (ep, table)):
        for name, (dtype, shape) in specs.items():
            d = group[name]
            if d.dtype != np.dtype(dtype):
                fail("%s dtype %s, expected %s" % (name, d.dtype, dtype))
            if d.shape != shape:
                fail("%s shape %s, expected %s" % (name, d.shape, shape))
            if d.chunks is None or d.compression != "gzip" or not d.shuffle:
                fail("%s not chunked + shuffle + gzip" % name)
    if h5py.check_string_dtype(ep["policy"].dtype) is None or ep["policy"].shape != (e,):
        fail("policy dtype %s shape %s" % (ep["policy"].dtype, ep["policy"].shape))
    policy = ep["policy"].asstr()[...]
    rewards = f["rewards"][...]
    obs = f["observations"][...]
    start, length, ret = ep["start"][...], ep["length"][...], ep["return"][...]
    if e and not (start[0] == 0 and np.all(start[1:] == np.cumsum(length)[:-1])):
        fail("episodes not contiguous")
    if int(length.sum()) != n:
        fail("episodes cover %d of %d steps" % (length.sum(), n))
    for i in range(e):
        s = float(rewards[start[i]:start[i] + length[i]].astype(np.float64).sum())
        if abs(s - ret[i]) > 1e-6 * max(1.0, abs(s)):
            fail("episode %d: return %r, rewards sum to %r" % (i, ret[i], s))
    if not np.all(np.isfinite(obs)):
        fail("non-finite observations")
    out = "OK %d %d %.6f" % (n, e, float(obs.sum()))
    if e > 1:
        out += " " + policy[1]
    sys.stdout.buffer.write(out.encode("utf-8") + b"\n")
)py";

// Writes a small dataset with h5py, as a D4RL/Minari user might.
//   plain:   contiguous, uncompressed, all attributes, variable-length strings
//   minimal: chunked + gzip, numpy bool terminals/timeouts, fixed-length
//            (bytes) strings, int32 dims, no provenance attributes
constexpr char kWriteScript[] = R"py(
import sys
import h5py
import numpy as np

path, variant = sys.argv[1], sys.argv[2]
n, obs_dim, act_dim = 11, 3, 2
obs = (np.arange(n * obs_dim, dtype=np.float32) / 8).reshape(n, obs_dim)
act = ((np.arange(n * act_dim, dtype=np.float32) - 7) / 4).reshape(n, act_dim)
rew = (np.arange(n, dtype=np.float32) - 5) / 4
term = np.zeros(n, dtype=bool)
term[3] = True
tout = np.zeros(n, dtype=bool)
tout[10] = True
start = np.array([0, 4, 5], dtype=np.int64)
length = np.array([4, 1, 6], dtype=np.int64)
ret = np.array([rew[s:s + l].astype(np.float64).sum() for s, l in zip(start, length)])
kw = {} if variant == "plain" else {"compression": "gzip", "chunks": True}
strings = h5py.string_dtype()
with h5py.File(path, "w") as f:
    f.attrs["format"] = "vte-trajectories"
    f.attrs["format_version"] = 1
    f.attrs["env_id"] = "Walker2d-v4"
    if variant == "plain":
        f.attrs["obs_dim"] = obs_dim
        f.attrs["act_dim"] = act_dim
        f.attrs["level_names"] = np.array(["flat", "hills"], dtype=strings)
        f.attrs["creator"] = "h5py"
        f.attrs["git_commit"] = "none"
        f.attrs["created"] = "2024-05-06T07:08:09Z"
        flags = np.uint8
        policy = np.array(["p0", "p1", "p\u00fc2"], dtype=strings)
    else:
        f.attrs["obs_dim"] = np.int32(obs_dim)
        f.attrs["act_dim"] = np.int32(act_dim)
        f.attrs["level_names"] = np.array([b"flat", b"hills"])
        flags = bool
        policy = np.array([b"p0", b"p1", b"p2"])
    f.create_dataset("observations", data=obs, **kw)
    f.create_dataset("next_observations", data=obs + 0.5, **kw)
    f.create_dataset("actions", data=act, **kw)
    f.create_dataset("rewards", data=rew, **kw)
    f.create_dataset("terminals", data=term.astype(flags), **kw)
    f.create_dataset("timeouts", data=tout.astype(flags), **kw)
    ep = f.create_group("episodes")
    ep.create_dataset("start", data=start, **kw)
    ep.create_dataset("length", data=length, **kw)
    ep.create_dataset("return", data=ret, **kw)
    ep.create_dataset("level", data=np.array([0, 1, -1], dtype=np.int32), **kw)
    ep.create_dataset("split", data=np.array([0, 0, 1], dtype=np.uint8), **kw)
    ep.create_dataset("seed", data=np.array([7, 8, 9], dtype=np.int64), **kw)
    ep.create_dataset("policy", data=policy, **kw)
)py";

using H5pyTest = data_testing::TempDirTest;

TEST_F(H5pyTest, H5pyReadsOurFile) {
  SKIP_WITHOUT_H5PY();
  const TrajectoryDataset ds = MakeDataset(9, 60, 21);
  const std::string path = Path("ours.h5");
  VTE_ASSERT_OK(WriteDataset(path, ds));
  double obs_sum = 0.0;
  for (float v : ds.observations) obs_sum += v;
  std::string out;
  const int rc = RunPython(kCheckScript, Path("check.py"),
                           {path, "Hopper-v4", "flat,hills,stairs"}, &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_THAT(out, HasSubstr(absl::StrCat("OK ", ds.num_steps(), " 9 ")));
  EXPECT_THAT(out,
              HasSubstr(" " + ds.episodes[1].policy + "\n"));  // UTF-8 intact
  double py_sum = 0.0;
  ASSERT_EQ(std::sscanf(out.c_str(), "OK %*d %*d %lf", &py_sum), 1) << out;
  EXPECT_NEAR(py_sum, obs_sum, 1e-3 * std::max(1.0, std::abs(obs_sum)));
}

TEST_F(H5pyTest, H5pyReadsOurEmptyFile) {
  SKIP_WITHOUT_H5PY();
  TrajectoryDataset ds;
  ds.attrs = data_testing::TestAttributes(17, 6);
  ds.attrs.level_names.clear();
  const std::string path = Path("empty.h5");
  VTE_ASSERT_OK(WriteDataset(path, ds));
  std::string out;
  EXPECT_EQ(
      RunPython(kCheckScript, Path("check.py"), {path, "Hopper-v4", ""}, &out),
      0)
      << out;
  EXPECT_THAT(out, HasSubstr("OK 0 0 "));
}

void ExpectH5pyDataset(const TrajectoryDataset& ds) {
  ASSERT_EQ(ds.num_steps(), 11);
  ASSERT_EQ(ds.num_episodes(), 3);
  EXPECT_EQ(ds.attrs.env_id, "Walker2d-v4");
  EXPECT_EQ(ds.attrs.obs_dim, 3);
  EXPECT_EQ(ds.attrs.act_dim, 2);
  EXPECT_EQ(ds.attrs.level_names, (std::vector<std::string>{"flat", "hills"}));
  for (int i = 0; i < 33; ++i) {
    EXPECT_EQ(ds.observations[i], i / 8.0f);
    EXPECT_EQ(ds.next_observations[i], i / 8.0f + 0.5f);
  }
  for (int i = 0; i < 22; ++i) EXPECT_EQ(ds.actions[i], (i - 7) / 4.0f);
  for (int i = 0; i < 11; ++i) {
    EXPECT_EQ(ds.rewards[i], (i - 5) / 4.0f);
    EXPECT_EQ(ds.terminals[i], i == 3 ? 1 : 0);
    EXPECT_EQ(ds.timeouts[i], i == 10 ? 1 : 0);
  }
  const int64_t start[] = {0, 4, 5}, length[] = {4, 1, 6}, seed[] = {7, 8, 9};
  const int32_t level[] = {0, 1, -1};
  const uint8_t split[] = {0, 0, 1};
  for (int e = 0; e < 3; ++e) {
    const EpisodeInfo& ep = ds.episodes[e];
    EXPECT_EQ(ep.start, start[e]);
    EXPECT_EQ(ep.length, length[e]);
    EXPECT_EQ(ep.seed, seed[e]);
    EXPECT_EQ(ep.level, level[e]);
    EXPECT_EQ(ep.split, split[e]);
    double sum = 0.0;
    for (int64_t t = start[e]; t < start[e] + length[e]; ++t)
      sum += (t - 5) / 4.0;
    EXPECT_DOUBLE_EQ(ep.ret, sum);
  }
}

TEST_F(H5pyTest, WeReadAnH5pyFile) {
  SKIP_WITHOUT_H5PY();
  const std::string path = Path("theirs.h5");
  std::string out;
  ASSERT_EQ(RunPython(kWriteScript, Path("write.py"), {path, "plain"}, &out), 0)
      << out;
  auto ds = ReadDataset(path);
  ASSERT_TRUE(ds.ok()) << ds.status();
  ExpectH5pyDataset(*ds);
  EXPECT_EQ(ds->attrs.creator, "h5py");
  EXPECT_EQ(ds->attrs.created, "2024-05-06T07:08:09Z");
  EXPECT_EQ(ds->episodes[2].policy,
            "p\xc3\xbc"
            "2");
}

TEST_F(H5pyTest, WeReadAMinimalD4rlStyleH5pyFile) {
  SKIP_WITHOUT_H5PY();
  const std::string path = Path("theirs.h5");
  std::string out;
  ASSERT_EQ(RunPython(kWriteScript, Path("write.py"), {path, "minimal"}, &out),
            0)
      << out;
  auto ds = ReadDataset(path);
  ASSERT_TRUE(ds.ok()) << ds.status();
  ExpectH5pyDataset(*ds);
  EXPECT_EQ(ds->attrs.creator, "");
  EXPECT_EQ(ds->episodes[2].policy, "p2");
  // What we read we can write back and h5py can check.
  const std::string again = Path("again.h5");
  VTE_ASSERT_OK(WriteDataset(again, *ds));
  EXPECT_EQ(RunPython(kCheckScript, Path("check.py"),
                      {again, "Walker2d-v4", "flat,hills"}, &out),
            0)
      << out;
}

}  // namespace
}  // namespace vte
