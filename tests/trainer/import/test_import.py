"""vte-trainer import on D4RL- and Minari-layout files written here with h5py:
labelled and unlabelled, and every malformation refused with a message
naming the file and the field, writing nothing under --out."""
import os
import subprocess

import h5py
import numpy as np
import pytest

OBS, ACT = 11, 3  # Hopper-v4's dimensions


def episode(rng, length, end="terminal"):
    obs = rng.normal(size=(length, OBS)).astype(np.float32)
    act = rng.uniform(-1, 1, size=(length, ACT)).astype(np.float32)
    rew = rng.normal(size=length).astype(np.float32)
    term = np.zeros(length, dtype=bool)
    tout = np.zeros(length, dtype=bool)
    if end == "terminal":
        term[-1] = True
    elif end == "timeout":
        tout[-1] = True
    return obs, act, rew, term, tout


def write_d4rl(path, episodes, next_obs=True, drop=None, edit=None):
    parts = list(zip(*episodes))
    data = {"observations": np.concatenate(parts[0]), "actions": np.concatenate(parts[1]),
            "rewards": np.concatenate(parts[2]), "terminals": np.concatenate(parts[3]),
            "timeouts": np.concatenate(parts[4])}
    if next_obs:
        data["next_observations"] = data["observations"] + 1
    if edit:
        edit(data)
    with h5py.File(path, "w") as f:
        for k, v in data.items():
            if k != drop:
                f.create_dataset(k, data=v)
    return data


def write_minari(folder, episodes, edit=None):
    os.makedirs(os.path.join(folder, "data"), exist_ok=True)
    with h5py.File(os.path.join(folder, "data", "main_data.hdf5"), "w") as f:
        for k, (obs, act, rew, term, tout) in enumerate(episodes):
            g = f.create_group("episode_%d" % k)
            last = obs[-1:] + 0.5
            fields = {"observations": np.concatenate([obs, last]).astype(np.float64),
                      "actions": act.astype(np.float64), "rewards": rew.astype(np.float64),
                      "terminations": term, "truncations": tout}
            if edit:
                edit(k, fields)
            for name, v in fields.items():
                if isinstance(v, dict):
                    sub = g.create_group(name)
                    for kk, vv in v.items():
                        sub.create_dataset(kk, data=vv)
                else:
                    g.create_dataset(name, data=v)
    return folder


def run_import(trainer, args):
    return subprocess.run([trainer, "import"] + args, capture_output=True, text=True,
                          timeout=120)


def read(path):
    with h5py.File(path, "r") as f:
        return {"obs": f["observations"][()], "next": f["next_observations"][()],
                "rewards": f["rewards"][()], "terminals": f["terminals"][()],
                "timeouts": f["timeouts"][()], "length": f["episodes/length"][()],
                "return": f["episodes/return"][()], "level": f["episodes/level"][()],
                "split": f["episodes/split"][()],
                "level_names": list(f.attrs.get("level_names", [])),
                "env_id": f.attrs["env_id"]}


def test_labelled_d4rl_and_minari_levels_in_one_call(trainer, tmp_path):
    rng = np.random.default_rng(1)
    low = [episode(rng, n, end) for n, end in [(5, "terminal"), (7, "timeout"), (4, "terminal")]]
    high = [episode(rng, n, "timeout") for n in (6, 8, 3)]
    write_d4rl(tmp_path / "low.hdf5", low, next_obs=False)
    write_minari(str(tmp_path / "high"), high)
    out = tmp_path / "ours.h5"
    r = run_import(trainer, ["--from", "d4rl", str(tmp_path / "low.hdf5"), "--level", "low",
                             "--from", "minari", str(tmp_path / "high"), "--level", "high",
                             "--env_id", "hopper", "--demos_per_level", "1", "--out", str(out)])
    assert r.returncode == 0, r.stderr
    d = read(out)
    assert d["env_id"] == "Hopper-v4"
    assert [n.decode() if isinstance(n, bytes) else n for n in d["level_names"]] == ["low", "high"]
    assert list(d["length"]) == [5, 7, 4, 6, 8, 3]
    assert list(d["level"]) == [0, 0, 0, 1, 1, 1]
    assert list(d["split"]) == [0, 0, 1, 0, 0, 1]  # the last of each level held out
    # returns recomputed from the rewards
    rewards = np.concatenate([e[2] for e in low + high])
    starts = np.cumsum([0] + list(d["length"]))
    for i in range(6):
        assert d["return"][i] == pytest.approx(rewards[starts[i]:starts[i + 1]].sum(), rel=1e-5)
    # D4RL without next_observations: the next row within the episode, the
    # last step its own; Minari: observations shifted by one
    first = low[0][0]
    np.testing.assert_allclose(d["next"][:4], first[1:], rtol=0, atol=0)
    np.testing.assert_allclose(d["next"][4], first[4])
    m0 = high[0][0]
    np.testing.assert_allclose(d["obs"][16:22], m0, rtol=1e-6)
    np.testing.assert_allclose(d["next"][21], m0[-1] + 0.5, rtol=1e-6)
    assert list(d["timeouts"][:16]) == [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0]
    info = subprocess.run([trainer, "dataset-info", str(out)], capture_output=True, text=True)
    assert info.returncode == 0 and "Hopper-v4: obs_dim 11, act_dim 3, 6 episodes" in info.stdout


def test_unlabelled_custom_task_with_next_observations(trainer, tmp_path):
    rng = np.random.default_rng(2)
    eps = [episode(rng, 4, "timeout") for _ in range(3)]
    data = write_d4rl(tmp_path / "robot.hdf5", eps)
    out = tmp_path / "robot.h5"
    r = run_import(trainer, ["--from", "d4rl", str(tmp_path / "robot.hdf5"),
                             "--env_id", "custom/arm", "--out", str(out)])
    assert r.returncode == 0, r.stderr
    d = read(out)
    assert d["env_id"] == "custom/arm"
    assert list(d["level"]) == [-1, -1, -1] and list(d["split"]) == [0, 0, 0]
    np.testing.assert_allclose(d["next"], data["next_observations"])


def rejects(trainer, tmp_path, args, *fragments):
    out = tmp_path / "out.h5"
    r = run_import(trainer, args + ["--out", str(out)])
    assert r.returncode == 2, (r.returncode, r.stderr)
    for fragment in fragments:
        assert fragment in r.stderr, r.stderr
    assert not out.exists()
    assert not any(p.name.startswith("out.h5") for p in tmp_path.iterdir())


@pytest.mark.parametrize("name,edit,drop,fragments", [
    ("missing", None, "rewards", ["rewards: dataset is missing"]),
    ("ragged", lambda d: d.update(actions=d["actions"][:-1]), None,
     ["actions has 11 rows, observations 12"]),
    ("nan", lambda d: d["observations"].__setitem__((3, 2), np.nan), None,
     ["observations: row 3 is not finite"]),
    ("strings", lambda d: d.update(rewards=np.array([b"x"] * 12)), None,
     ["rewards: stored as", "expected numbers"]),
    ("flag_value", lambda d: d.update(terminals=np.where(d["terminals"], 2, 0)), None,
     ["terminals: row", "expected 0 or 1"]),
    ("no_end", lambda d: d["timeouts"].__setitem__(-1, False), None,
     ["end without a terminal or timeout flag"]),
    ("rank", lambda d: d.update(rewards=d["rewards"][:, None]), None,
     ["rewards: expected 1 dimension, found 2"]),
])
def test_malformed_d4rl_is_refused_naming_file_and_field(trainer, tmp_path, name, edit, drop,
                                                        fragments):
    rng = np.random.default_rng(3)
    path = tmp_path / (name + ".hdf5")
    write_d4rl(path, [episode(rng, 5, "terminal"), episode(rng, 7, "timeout")], edit=edit,
               drop=drop)
    rejects(trainer, tmp_path, ["--from", "d4rl", str(path), "--env_id", "hopper"],
            str(path), *fragments)


@pytest.mark.parametrize("name,edit,fragments", [
    ("dict_obs", lambda k, f: f.update(observations={"a": f["observations"]}) if k == 1 else None,
     ["episode_1/observations: is a group"]),
    ("no_end", lambda k, f: f["truncations"].__setitem__(-1, False) if k == 0 else None,
     ["episode_0/terminations / truncations: the last step has neither flag"]),
    ("obs_rows", lambda k, f: f.update(observations=f["observations"][:-1]) if k == 0 else None,
     ["episode_0/observations has 5 rows, expected 6"]),
    ("missing", lambda k, f: f.pop("rewards") if k == 1 else None,
     ["episode_1/rewards: dataset is missing"]),
])
def test_malformed_minari_is_refused_naming_file_and_field(trainer, tmp_path, name, edit,
                                                          fragments):
    rng = np.random.default_rng(4)
    folder = write_minari(str(tmp_path / name),
                          [episode(rng, 5, "timeout"), episode(rng, 6, "terminal")], edit=edit)
    rejects(trainer, tmp_path, ["--from", "minari", folder, "--env_id", "hopper"],
            os.path.join(folder, "data", "main_data.hdf5"), *fragments)


def test_bad_arguments_are_refused(trainer, tmp_path):
    rng = np.random.default_rng(5)
    path = tmp_path / "a.hdf5"
    write_d4rl(path, [episode(rng, 5, "terminal")])
    rejects(trainer, tmp_path, ["--from", "d4rl", str(path), "--env_id", "Ant-v9"],
            "--env_id: unknown environment 'Ant-v9'", "custom/<name>")
    rejects(trainer, tmp_path, ["--from", "d4rl", str(path), "--env_id", "walker2d"],
            "--env_id Walker2d-v4 has obs_dim 17")
    rejects(trainer, tmp_path, ["--from", "csv", str(path), "--env_id", "hopper"],
            "'csv' is not d4rl or minari")
    rejects(trainer, tmp_path, ["--from", "d4rl", str(path), "--level", "x", "--env_id", "hopper",
                                "--demos_per_level", "1"], "level x has only 1 episodes")
    rejects(trainer, tmp_path, ["--from", "minari", str(tmp_path / "nowhere"), "--env_id",
                                "hopper"], "not a Minari dataset folder")


def test_an_existing_output_is_kept(trainer, tmp_path):
    rng = np.random.default_rng(6)
    path = tmp_path / "a.hdf5"
    write_d4rl(path, [episode(rng, 5, "terminal")])
    out = tmp_path / "keep.h5"
    out.write_bytes(b"precious")
    r = run_import(trainer, ["--from", "d4rl", str(path), "--env_id", "hopper", "--out", str(out)])
    assert r.returncode == 2 and "exists; nothing was written" in r.stderr
    assert out.read_bytes() == b"precious"


def test_train_your_own_from_a_d4rl_file_to_a_served_name(trainer, tmp_path):
    """The README's own-data example: import three levels of a custom task,
    then scripts/train-your-own.sh trains and registers it (tiny config)."""
    rng = np.random.default_rng(7)
    files = []
    for level, mean in [("low", -0.5), ("medium", 0.0), ("high", 0.5)]:
        eps = []
        for _ in range(12):
            obs, act, rew, term, tout = episode(rng, int(rng.integers(20, 30)), "timeout")
            act = np.clip(mean + 0.1 * act, -1, 1).astype(np.float32)
            rew = (rew * 0.1 + 1 + mean).astype(np.float32)
            eps.append((obs, act, rew, term, tout))
        path = tmp_path / ("%s.hdf5" % level)
        write_d4rl(path, eps)
        files += ["--from", "d4rl", str(path), "--level", level]
    data = tmp_path / "arm.h5"
    r = run_import(trainer, files + ["--env_id", "custom/arm", "--demos_per_level", "2",
                                     "--out", str(data)])
    assert r.returncode == 0, r.stderr
    source = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
    build = os.path.dirname(os.path.dirname(os.path.abspath(trainer)))
    models = tmp_path / "models"
    env = dict(os.environ, BUILD_DIR=build, VTE_RUNS=str(tmp_path / "runs"))
    run = subprocess.run([os.path.join(source, "scripts", "train-your-own.sh"), str(data), "arm",
                          "--config", os.path.join(source, "tests", "testdata",
                                                   "tiny_pipeline.pbtxt"),
                          "--models", str(models), "--serve"],
                         capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stdout + run.stderr
    manifest = (models / "arm" / "1" / "manifest.pbtxt").read_text()
    assert 'env_id: "custom/arm"' in manifest
    assert 'models { name: "arm" }' in (models / "models.pbtxt").read_text()
