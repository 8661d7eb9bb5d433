"""Each call of vte_client.Client against a real vte-server: shapes, dtypes
and the version that answered."""
import numpy as np
import pytest

from trajectories import ACT_DIM, EMBEDDING_DIM, LEVELS, OBS_DIM, batch, trajectory


def test_models_lists_both_served_versions(client):
    (m,) = client.models()
    assert (m.name, m.env_id, m.latest_version) == ("hopper", "Hopper-v4", 2)
    assert [(v.version, v.state) for v in m.versions] == [(1, "AVAILABLE"), (2, "AVAILABLE")]


def test_metadata_has_the_dims_levels_and_configured_limits(client, servers):
    meta = client.metadata("hopper")
    assert (meta.model, meta.version) == ("hopper", 2)
    assert (meta.obs_dim, meta.act_dim, meta.embedding_dim) == (OBS_DIM, ACT_DIM, EMBEDDING_DIM)
    assert meta.level_names == LEVELS
    assert meta.loaded_versions == [1, 2]
    assert meta.manifest.env_id == "Hopper-v4"
    assert meta.limits.max_trajectories_per_call == 256  # the server's default
    assert client.metadata("hopper", version=1).version == 1

    import vte_client
    with vte_client.Client(servers["few_items"].target) as few:
        limits = few.metadata("hopper").limits
    assert (limits.max_trajectories_per_call, limits.max_total_steps_per_call,
            limits.max_states_per_call) == (3, 100, 4)


def test_embed_one_trajectory_drops_the_batch_axis(client):
    obs, act = trajectory(30, seed=1)
    e = client.embed("hopper", obs, act)
    assert (e.model, e.version) == ("hopper", 2)
    assert e.mean.shape == (EMBEDDING_DIM,) and e.mean.dtype == np.float32
    assert e.log_variance.shape == (EMBEDDING_DIM,) and e.log_variance.dtype == np.float32
    assert e.ood is None
    assert np.all(np.isfinite(e.mean))


def test_embed_batch_as_list_or_3d_array_in_input_order(client):
    obs, act = batch([10, 25, 40], seed=2)
    e = client.embed("hopper", obs, act)
    assert e.mean.shape == (3, EMBEDDING_DIM) and e.log_variance.shape == (3, EMBEDDING_DIM)
    for i in range(3):  # row i is trajectory i
        one = client.embed("hopper", obs[i], act[i])
        np.testing.assert_allclose(e.mean[i], one.mean, rtol=1e-5, atol=1e-6)
    same = batch([20, 20], seed=3)
    stacked = client.embed("hopper", np.stack(same[0]), np.stack(same[1]))
    listed = client.embed("hopper", same[0], same[1])
    assert stacked.mean.shape == (2, EMBEDDING_DIM)
    np.testing.assert_array_equal(stacked.mean, listed.mean)


def test_embed_pinned_version_answers_from_that_version(client):
    obs, act = trajectory(30, seed=4)
    v1 = client.embed("hopper", obs, act, version=1)
    v2 = client.embed("hopper", obs, act)
    assert (v1.version, v2.version) == (1, 2)
    assert not np.allclose(v1.mean, v2.mean)  # other weights


def test_classify_embeddings_shapes_and_names(client):
    e = client.embed("hopper", *batch([15, 30, 45, 60], seed=5))
    c = client.classify("hopper", e.mean)
    assert (c.model, c.version) == ("hopper", 2)
    assert c.level.shape == (4,) and c.level.dtype == np.int32
    assert c.probabilities.shape == (4, 3) and c.probabilities.dtype == np.float32
    np.testing.assert_allclose(c.probabilities.sum(axis=1), 1.0, rtol=1e-5)
    np.testing.assert_array_equal(c.level, c.probabilities.argmax(axis=1))
    assert c.level_names == LEVELS
    assert c.level_name == [LEVELS[i] for i in c.level]

    one = client.classify("hopper", e.mean[2])
    assert one.level == c.level[2] and one.level_name == c.level_name[2]
    assert one.probabilities.shape == (3,)


def test_classify_and_predict_return_of_trajectories_equal_those_of_their_embeddings(client):
    obs, act = batch([12, 33, 50], seed=6)
    e = client.embed("hopper", obs, act)
    by_trajectory = client.classify("hopper", observations=obs, actions=act)
    by_embedding = client.classify("hopper", e.mean)
    np.testing.assert_allclose(by_trajectory.probabilities, by_embedding.probabilities,
                               rtol=1e-5, atol=1e-6)
    r_t = client.predict_return("hopper", observations=obs, actions=act)
    r_e = client.predict_return("hopper", e.mean)
    np.testing.assert_allclose(r_t.returns, r_e.returns, rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="either embeddings or observations"):
        client.classify("hopper", e.mean, observations=obs, actions=act)


def test_predict_return_shapes(client):
    e = client.embed("hopper", *batch([20, 40], seed=7))
    r = client.predict_return("hopper", e.mean)
    assert (r.model, r.version) == ("hopper", 2)
    assert r.returns.shape == (2,) and r.returns.dtype == np.float32
    one = client.predict_return("hopper", e.mean[1])
    assert one.returns.shape == () and one.returns == pytest.approx(r.returns[1], rel=1e-5)


def test_an_embed_result_answers_downstream_calls_from_its_version(client):
    obs, act = trajectory(40, seed=8)
    e1 = client.embed("hopper", obs, act, version=1)
    assert client.classify("hopper", e1).version == 1
    assert client.predict_return("hopper", e1).version == 1
    assert client.act("hopper", obs[0], e1).version == 1
    # an explicit version wins; raw arrays get the newest
    assert client.classify("hopper", e1, version=2).version == 2
    assert client.classify("hopper", e1.mean).version == 2


def test_act_shapes_dtypes_and_range(client):
    obs, act = trajectory(40, seed=9)
    e = client.embed("hopper", obs, act)
    states = obs[:5]
    a = client.act("hopper", states, e.mean)  # one embedding for all states
    assert (a.model, a.version) == ("hopper", 2)
    assert a.actions.shape == (5, ACT_DIM) and a.actions.dtype == np.float32
    assert np.all(np.abs(a.actions) <= 1.0)
    per_state = client.act("hopper", states, np.tile(e.mean, (5, 1)))
    np.testing.assert_allclose(per_state.actions, a.actions, rtol=1e-5, atol=1e-6)
    one = client.act("hopper", states[3], e.mean)
    assert one.actions.shape == (ACT_DIM,)
    np.testing.assert_allclose(one.actions, a.actions[3], rtol=1e-5, atol=1e-6)


def test_act_sample_is_reproducible_by_seed(client):
    obs, act = trajectory(20, seed=10)
    e = client.embed("hopper", obs, act)
    first = client.act("hopper", obs[:4], e, sample=True, seed=7)
    again = client.act("hopper", obs[:4], e, sample=True, seed=7)
    other = client.act("hopper", obs[:4], e, sample=True, seed=8)
    np.testing.assert_array_equal(first.actions, again.actions)
    assert not np.array_equal(first.actions, other.actions)
