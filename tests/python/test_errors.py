"""Failures as typed exceptions carrying the server's code and message, and
the input errors the client raises (ValueError) before sending."""
import shutil
import socket
import subprocess

import grpc
import numpy as np
import pytest

import vte_client
from vte_client._proto import vte_service_pb2 as pb
from vte_client._proto import vte_service_pb2_grpc as pb_grpc
from processes import free_port
from trajectories import batch, trajectory


def raw_embed_error(target, request):
    """The status of an Embed sent with the bare generated stub."""
    with grpc.insecure_channel(target) as channel:
        with pytest.raises(grpc.RpcError) as raised:
            pb_grpc.VteServiceStub(channel).Embed(request, timeout=30)
    return raised.value.code(), raised.value.details()


def trajectory_message(obs, act):
    return pb.Trajectory(steps=obs.shape[0], observations=obs.ravel().tolist(),
                         actions=act.ravel().tolist())


def test_unknown_model_raises_not_found_with_the_servers_message(client, server):
    obs, act = trajectory(10, seed=20)
    with pytest.raises(vte_client.NotFoundError) as raised:
        client.embed("no_such_model", obs, act)
    code, details = raw_embed_error(server.target, pb.EmbedRequest(
        model_spec=pb.ModelSpec(name="no_such_model"),
        trajectories=[trajectory_message(obs, act)]))
    assert raised.value.code == code == grpc.StatusCode.NOT_FOUND
    assert raised.value.message == details
    assert "no_such_model" in details
    assert isinstance(raised.value, vte_client.VteError)
    # a batch (which reads the limits first) and the other calls alike
    with pytest.raises(vte_client.NotFoundError, match="no_such_model"):
        client.embed("no_such_model", *batch([5, 6], seed=21))
    with pytest.raises(vte_client.NotFoundError):
        client.act("no_such_model", obs[0], np.zeros(4))
    with pytest.raises(vte_client.NotFoundError):
        client.metadata("hopper", version=9)


def test_wrong_observation_width_raises_invalid_argument_from_the_server(client, server):
    """The client does not know the model's dims: the server checks them."""
    obs, act = trajectory(10, seed=22)
    narrow = obs[:, :10]
    with pytest.raises(vte_client.InvalidArgumentError) as raised:
        client.embed("hopper", narrow, act)
    code, details = raw_embed_error(server.target, pb.EmbedRequest(
        model_spec=pb.ModelSpec(name="hopper"), trajectories=[trajectory_message(narrow, act)]))
    assert raised.value.code == code == grpc.StatusCode.INVALID_ARGUMENT
    assert raised.value.message == details
    assert "trajectories[0].observations" in details
    with pytest.raises(vte_client.InvalidArgumentError, match="NaN"):
        bad = obs.copy()
        bad[3, 2] = np.nan
        client.embed("hopper", bad, act)
    with pytest.raises(vte_client.InvalidArgumentError):
        client.act("hopper", np.zeros((2, 11)), np.zeros(3))  # embedding_dim is 4


def test_malformed_shapes_raise_value_error_before_sending(client, server):
    obs, act = trajectory(10, seed=23)
    before = server.requests("Embed")
    with pytest.raises(ValueError, match="10 steps of observations, 9 of actions"):
        client.embed("hopper", obs, act[:9])
    with pytest.raises(ValueError, match="2-D"):
        client.embed("hopper", [obs.ravel()], [act])
    with pytest.raises(ValueError, match="trajectories"):
        client.embed("hopper", [obs, obs], [act])
    with pytest.raises(ValueError, match="rewards"):
        client.embed("hopper", obs, act, rewards=np.zeros(9))
    with pytest.raises(ValueError, match="1-D array"):
        client.classify("hopper", np.zeros((2, 2, 4)))
    assert server.requests("Embed") == before  # nothing was sent


def test_over_a_limit_raises_resource_exhausted(servers):
    obs, act = trajectory(150, seed=24)  # one trajectory over 100 steps per call
    with vte_client.Client(servers["few_items"].target) as few:
        with pytest.raises(vte_client.ResourceExhaustedError) as raised:
            few.embed("hopper", obs, act)
        with pytest.raises(vte_client.ResourceExhaustedError):
            few.act("hopper", obs[:5], np.zeros(4))  # 4 states per call, never split
    assert raised.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert "max_total_steps_per_call" in raised.value.message


def test_what_the_model_lacks_raises_failed_precondition(client):
    obs, act = trajectory(10, seed=25)
    with pytest.raises(vte_client.FailedPreconditionError, match="with_ood_score"):
        client.embed("hopper", obs, act, with_ood_score=True)
    with pytest.raises(vte_client.FailedPreconditionError) as raised:
        client.search("hopper", np.zeros(4), k=3)
    assert raised.value.code == grpc.StatusCode.FAILED_PRECONDITION


def test_deadline_exceeded():
    # a listener that completes TCP but never speaks HTTP/2 cannot answer in
    # time however fast the machine is (a real server can beat a 1 ms deadline)
    obs, act = trajectory(200, seed=26)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as mute:
        mute.bind(("127.0.0.1", 0))
        mute.listen(8)
        target = "127.0.0.1:%d" % mute.getsockname()[1]
        with vte_client.Client(target, timeout=0.3) as hasty:
            with pytest.raises(vte_client.DeadlineExceededError) as raised:
                hasty.embed("hopper", obs, act)
    assert raised.value.code == grpc.StatusCode.DEADLINE_EXCEEDED


def test_no_server_raises_unavailable():
    with vte_client.Client("127.0.0.1:%d" % free_port(), timeout=10.0) as nowhere:
        with pytest.raises(vte_client.UnavailableError) as raised:
            nowhere.models()
    assert raised.value.code == grpc.StatusCode.UNAVAILABLE


def test_tls_arguments(server, tmp_path):
    with pytest.raises(ValueError, match="tls_cert and tls_key"):
        vte_client.Client(server.target, tls_cert=b"cert")
    with pytest.raises(ValueError, match="cannot read"):
        vte_client.Client(server.target, tls_ca=tmp_path / "missing.pem")
    if shutil.which("openssl") is None:
        pytest.skip("no openssl to make a certificate")
    key, cert = tmp_path / "key.pem", tmp_path / "cert.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=localhost", "-keyout", str(key), "-out", str(cert)],
                   check=True, capture_output=True)
    # a TLS channel to this plaintext server fails its handshake
    with vte_client.Client(server.target, tls_ca=cert, tls_cert=cert, tls_key=key,
                           timeout=10.0) as tls:
        with pytest.raises(vte_client.UnavailableError):
            tls.models()


class FakeRpcError(grpc.RpcError):
    def __init__(self, code, details):
        self._code, self._details = code, details

    def code(self):
        return self._code

    def details(self):
        return self._details


@pytest.mark.parametrize("code,kind", [
    (grpc.StatusCode.INVALID_ARGUMENT, vte_client.InvalidArgumentError),
    (grpc.StatusCode.NOT_FOUND, vte_client.NotFoundError),
    (grpc.StatusCode.RESOURCE_EXHAUSTED, vte_client.ResourceExhaustedError),
    (grpc.StatusCode.FAILED_PRECONDITION, vte_client.FailedPreconditionError),
    (grpc.StatusCode.UNAVAILABLE, vte_client.UnavailableError),
    (grpc.StatusCode.PERMISSION_DENIED, vte_client.PermissionDeniedError),
    (grpc.StatusCode.DEADLINE_EXCEEDED, vte_client.DeadlineExceededError),
    (grpc.StatusCode.INTERNAL, vte_client.VteError),
])
def test_every_status_code_maps_to_its_exception(code, kind):
    from vte_client.errors import from_rpc_error
    e = from_rpc_error(FakeRpcError(code, "model_spec.name: the message"))
    assert type(e) is kind
    assert (e.code, e.message) == (code, "model_spec.name: the message")
    assert str(e) == "%s: model_spec.name: the message" % code.name
