"""StreamEmbed through Client.stream(): updates when due, a final update
equal to Embed of the whole trajectory, and errors as typed exceptions."""
import numpy as np
import pytest

import vte_client
from trajectories import EMBEDDING_DIM, LEVELS, trajectory


def test_stream_yields_updates_when_due_and_a_final_equal_to_embed(client):
    obs, act = trajectory(10, seed=40)
    with client.stream("hopper", update_every=4) as stream:
        got = [stream.send(obs[i:i + n], act[i:i + n]) for i, n in ((0, 3), (3, 3), (6, 3))]
        got.append(stream.send(obs[9], act[9]))  # one step as 1-D arrays
        assert stream.steps == 10
    # steps 3: none; 6 and 9 cross 4 and 8; 10 is before the next, 12
    assert [u is not None for u in got] == [False, True, True, False]
    assert [u.steps for u in stream.updates] == [6, 9, 10]
    assert [u.final for u in stream.updates] == [False, False, True]
    final = stream.final
    assert final is stream.updates[-1]
    assert (final.model, final.version) == ("hopper", 2)
    assert final.mean.shape == (EMBEDDING_DIM,) and final.mean.dtype == np.float32
    assert final.probabilities.shape == (len(LEVELS),)
    assert final.level_name == LEVELS[final.level]

    whole = client.embed("hopper", obs, act)
    np.testing.assert_allclose(final.mean, whole.mean, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(final.log_variance, whole.log_variance, rtol=1e-5, atol=1e-6)
    c = client.classify("hopper", whole)
    np.testing.assert_allclose(final.probabilities, c.probabilities, rtol=1e-5, atol=1e-6)
    r = client.predict_return("hopper", whole)
    assert final.predicted_return == pytest.approx(float(r.returns), rel=1e-4, abs=1e-5)
    # the update after 6 steps is the embedding of those 6
    six = client.embed("hopper", obs[:6], act[:6])
    np.testing.assert_allclose(stream.updates[0].mean, six.mean, rtol=1e-5, atol=1e-6)


def test_stream_close_returns_the_final_update_once(client):
    obs, act = trajectory(5, seed=41)
    stream = client.stream("hopper", update_every=100, version=1)
    assert stream.send(obs, act) is None
    final = stream.close()
    assert (final.final, final.steps, final.version) == (True, 5, 1)
    with pytest.raises(RuntimeError, match="closed"):
        stream.close()
    with pytest.raises(RuntimeError, match="closed"):
        stream.send(obs, act)


def test_stream_of_an_unknown_model_raises_not_found(client):
    obs, act = trajectory(3, seed=42)
    with pytest.raises(vte_client.NotFoundError, match="no_such_model"):
        with client.stream("no_such_model", update_every=1) as stream:
            stream.send(obs, act)


def test_stream_with_wrong_sizes_raises_invalid_argument(client):
    obs, act = trajectory(3, seed=43)
    with pytest.raises(vte_client.InvalidArgumentError, match="observations"):
        with client.stream("hopper", update_every=1) as stream:
            stream.send(obs[:, :10], act)
    with client.stream("hopper") as stream:
        with pytest.raises(ValueError, match="3 steps of observations, 2 of actions"):
            stream.send(obs, act[:2])
        stream.send(obs, act)  # the stream is still usable
