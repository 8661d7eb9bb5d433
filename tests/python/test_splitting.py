"""Batches larger than the server's per-call limits are split into calls
(counted by the server's vte_requests_total) whose results, concatenated in
input order, equal the answer of one call to a server with the default
limits."""
import grpc
import numpy as np
import pytest

import vte_client
from vte_client._proto import vte_service_pb2 as pb
from vte_client._proto import vte_service_pb2_grpc as pb_grpc
from trajectories import batch


@pytest.fixture
def few_items(servers):
    with vte_client.Client(servers["few_items"].target) as c:
        yield c


@pytest.fixture
def few_bytes(servers):
    with vte_client.Client(servers["few_bytes"].target) as c:
        yield c


def embed_in_calls(client, server, obs, act, **kwargs):
    """(EmbedResult, number of Embed calls the server answered for it)."""
    before = server.requests("Embed")
    result = client.embed("hopper", obs, act, **kwargs)
    return result, server.requests("Embed") - before


def assert_same_embeddings(split, whole):
    assert (split.model, split.version) == (whole.model, whole.version)
    assert split.mean.shape == whole.mean.shape
    np.testing.assert_allclose(split.mean, whole.mean, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(split.log_variance, whole.log_variance, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("lengths,calls", [
    ([20] * 10, 4),   # 3 trajectories per call bind: 3 + 3 + 3 + 1
    ([45] * 6, 3),    # 100 steps per call bind: 2 + 2 + 2
    ([30, 30, 30, 30, 80, 10, 10, 60, 50], 5),  # both: 3 | 30 | 80+10+10 | 60 | 50
])
def test_embed_split_by_items_and_steps_equals_one_call(client, server, servers, few_items,
                                                        lengths, calls):
    obs, act = batch(lengths, seed=len(lengths))
    whole, whole_calls = embed_in_calls(client, server, obs, act)
    assert whole_calls == 1
    split, split_calls = embed_in_calls(few_items, servers["few_items"], obs, act)
    assert split_calls == calls
    assert_same_embeddings(split, whole)


def test_embed_split_by_message_bytes_equals_one_call(client, server, servers, few_bytes):
    # 60 steps x (11 + 3) floats = 3360 bytes: two trajectories per 8 KiB call
    obs, act = batch([60] * 7, seed=30)
    whole, _ = embed_in_calls(client, server, obs, act)
    split, split_calls = embed_in_calls(few_bytes, servers["few_bytes"], obs, act)
    assert split_calls == 4
    assert_same_embeddings(split, whole)


def test_the_unsplit_batch_is_refused_by_the_small_limits(servers):
    obs, act = batch([20] * 4, seed=31)
    request = pb.EmbedRequest(model_spec=pb.ModelSpec(name="hopper"), trajectories=[
        pb.Trajectory(steps=o.shape[0], observations=o.ravel().tolist(),
                      actions=a.ravel().tolist()) for o, a in zip(obs, act)])
    with grpc.insecure_channel(servers["few_items"].target) as channel:
        with pytest.raises(grpc.RpcError) as raised:
            pb_grpc.VteServiceStub(channel).Embed(request, timeout=30)
    assert raised.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED


def test_split_calls_stay_on_one_version(few_items, servers):
    obs, act = batch([20] * 7, seed=32)
    v1, calls = embed_in_calls(few_items, servers["few_items"], obs, act, version=1)
    assert calls == 3 and v1.version == 1
    latest = few_items.embed("hopper", obs, act)
    assert latest.version == 2
    assert not np.allclose(v1.mean, latest.mean)


def test_classify_and_predict_return_split_both_input_forms(client, servers, few_items):
    obs, act = batch([20] * 10, seed=33)
    e = client.embed("hopper", obs, act)
    few = servers["few_items"]
    for call in ("classify", "predict_return"):
        method = "Classify" if call == "classify" else "PredictReturn"
        whole = getattr(client, call)("hopper", e.mean)
        before = few.requests(method)
        by_embedding = getattr(few_items, call)("hopper", e.mean)  # 4 rows per call
        by_trajectory = getattr(few_items, call)("hopper", observations=obs, actions=act)
        assert few.requests(method) - before == 3 + 4
        field = "probabilities" if call == "classify" else "returns"
        for split in (by_embedding, by_trajectory):
            np.testing.assert_allclose(getattr(split, field), getattr(whole, field),
                                       rtol=1e-5, atol=1e-5)
