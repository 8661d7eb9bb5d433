"""Client of vte.v1.VteService (proto/vte/v1/vte_service.proto, whose
comments are the API reference).

Every call names a model and optionally a version (0 = the newest the
server has loaded) and returns a result dataclass (results.py) naming the
version that answered. Unary calls get a deadline of `timeout` seconds
each. Failures raise VteError subclasses (errors.py); malformed input
found before sending raises ValueError (inputs.py says which).

Batches larger than one call allows are split by the server's limits
(GetModelMetadata, fetched once per model and cached): Embed always, and
Classify, PredictReturn and Search for both their input forms; results
come back concatenated in input order. The calls after the first are
pinned to the version that answered the first, so one result never mixes
versions (a NotFoundError if that version is unloaded in between). Act is
never split: a sampled call's actions depend on how its states are
grouped under one seed.

Thread-safe: calls may be made from several threads at once (the channel
and stubs are; the limits cache is guarded). A stream (stream()) belongs
to one thread.
"""
import os
import threading

import grpc
import numpy as np

from . import call_planner, errors, inputs
from ._proto import vte_service_pb2 as pb
from ._proto import vte_service_pb2_grpc as pb_grpc
from .results import (ActResult, ClassifyResult, EmbedResult, ModelMetadata, ModelSummary,
                      ModelVersionStatus, Neighbor, OodScores, PredictReturnResult,
                      SearchResult, ServingLimits, drop_batch_axis)
from .stream import EmbedStream

_STATE_NAMES = {v: k for k, v in pb.ModelVersionStatus.State.items()}


def _pem(value, what):
    """PEM bytes from bytes, or from a path (str or os.PathLike)."""
    if value is None or isinstance(value, bytes):
        return value
    try:
        with open(os.fspath(value), "rb") as f:
            return f.read()
    except OSError as e:
        raise ValueError("%s: cannot read %s: %s" % (what, value, e)) from e


def channel_credentials(tls_ca=None, tls_cert=None, tls_key=None):
    """grpc.ssl_channel_credentials for the TLS arguments (PEM bytes or file
    paths), or None (plaintext) when all three are None. tls_ca None with a
    client certificate trusts gRPC's default roots."""
    if tls_ca is None and tls_cert is None and tls_key is None:
        return None
    if (tls_cert is None) != (tls_key is None):
        raise ValueError("tls_cert and tls_key: give both (a client certificate and its key) "
                         "or neither")
    return grpc.ssl_channel_credentials(
        root_certificates=_pem(tls_ca, "tls_ca"), private_key=_pem(tls_key, "tls_key"),
        certificate_chain=_pem(tls_cert, "tls_cert"))


def _limits(proto):
    return ServingLimits(
        max_steps_per_trajectory=proto.max_steps_per_trajectory,
        max_trajectories_per_call=proto.max_trajectories_per_call,
        max_states_per_call=proto.max_states_per_call,
        max_total_steps_per_call=proto.max_total_steps_per_call,
        max_message_bytes=proto.max_message_bytes, max_search_k=proto.max_search_k,
        max_streams=proto.max_streams,
        stream_idle_timeout_seconds=proto.stream_idle_timeout_seconds)


def _matrix(rows, width):
    """(len(rows), width) float32 array of repeated-float fields."""
    out = np.empty((len(rows), width), dtype=np.float32)
    for i, r in enumerate(rows):
        out[i] = r
    return out


def _pinned_version(embeddings, version):
    """(raw rows, version): an EmbedResult brings its means and, unless a
    version is given, the version that made them."""
    if isinstance(embeddings, EmbedResult):
        return embeddings.mean, embeddings.version if version is None else version
    return embeddings, 0 if version is None else version


class Client:
    """A channel to one vte-server (or a balanced set of them).

    target: "host:port", or "dns:///name:port" to spread calls round-robin
      over every address behind a name.
    tls_ca, tls_cert, tls_key: PEM bytes or file paths; any of them makes
      the channel TLS (grpc.ssl_channel_credentials), tls_cert and tls_key
      go together (mutual TLS).
    timeout: seconds each unary call may take (DeadlineExceededError).
    options: extra gRPC channel arguments, [(name, value), ...].
    """

    def __init__(self, target, tls_ca=None, tls_cert=None, tls_key=None, timeout=30.0,
                 options=None):
        # the server's limits bound requests; replies are not capped here
        opts = [("grpc.max_receive_message_length", -1),
                ("grpc.max_send_message_length", -1),
                ("grpc.lb_policy_name", "round_robin")] + list(options or [])
        credentials = channel_credentials(tls_ca, tls_cert, tls_key)
        if credentials is None:
            self._channel = grpc.insecure_channel(target, options=opts)
        else:
            self._channel = grpc.secure_channel(target, credentials, options=opts)
        self._stub = pb_grpc.VteServiceStub(self._channel)
        self._timeout = timeout
        self._limits_lock = threading.Lock()
        self._limits_by_model = {}

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # --- models ---------------------------------------------------------

    def models(self):
        """The models and versions the server serves: [ModelSummary]."""
        response = self._unary(self._stub.ListModels, pb.ListModelsRequest())
        return [ModelSummary(
            name=m.name, env_id=m.env_id, latest_version=m.latest_version,
            versions=[ModelVersionStatus(v.version, _STATE_NAMES.get(v.state, str(v.state)),
                                         v.error) for v in m.versions])
                for m in response.models]

    def metadata(self, model, version=0):
        """Dims, level names, manifest and limits of one model version."""
        r = self._unary(self._stub.GetModelMetadata,
                        pb.GetModelMetadataRequest(model_spec=self._spec(model, version)))
        limits = _limits(r.limits)
        with self._limits_lock:
            self._limits_by_model[model] = limits
        return ModelMetadata(
            model=r.model_spec.name, version=r.model_spec.version, env_id=r.env_id,
            obs_dim=r.obs_dim, act_dim=r.act_dim, embedding_dim=r.embedding_dim,
            level_names=list(r.level_names), loaded_versions=list(r.loaded_versions),
            limits=limits, manifest=r.manifest)

    # --- embeddings -----------------------------------------------------

    def embed(self, model, observations, actions, rewards=None, with_ood_score=False,
              version=0):
        """Posterior mean and log-variance of q(e | tau) per trajectory.

        observations, actions (and rewards, which a GCPC model requires):
        one trajectory as 2-D arrays or a batch (inputs.py). with_ood_score
        also scores each trajectory's distance from the training data
        (FailedPreconditionError for a model without calibration).
        """
        trajectories, single = inputs.trajectories(observations, actions, rewards)
        base = pb.EmbedRequest(model_spec=self._spec(model, version),
                               with_ood_score=with_ood_score)
        responses = self._split_trajectories(
            model, version, trajectories, base.ByteSize(),
            lambda spec, part: pb.EmbedRequest(model_spec=spec, trajectories=part,
                                               with_ood_score=with_ood_score),
            self._stub.Embed)
        embeddings = [e for r in responses for e in r.embeddings]
        dim = responses[0].embedding_dim
        ood = None
        if with_ood_score:
            ood = OodScores(
                score=np.array([e.ood.score for e in embeddings], dtype=np.float32),
                calibration_quantile=np.array([e.ood.calibration_quantile for e in embeddings],
                                              dtype=np.float32),
                beyond_p95=np.array([e.ood.beyond_p95 for e in embeddings], dtype=bool),
                beyond_p99=np.array([e.ood.beyond_p99 for e in embeddings], dtype=bool))
            if single:
                ood = drop_batch_axis(ood, True, ("score", "calibration_quantile",
                                                  "beyond_p95", "beyond_p99"))
        result = EmbedResult(
            model=responses[0].model_spec.name, version=responses[0].model_spec.version,
            mean=_matrix([e.mean for e in embeddings], dim),
            log_variance=_matrix([e.log_variance for e in embeddings], dim), ood=ood)
        return drop_batch_axis(result, single, ("mean", "log_variance"))

    def classify(self, model, embeddings=None, observations=None, actions=None, rewards=None,
                 version=None):
        """Ability level per embedding, or per trajectory (given instead as
        observations and actions, embedded first by the server).

        embeddings: raw posterior means, one 1-D or a batch 2-D, or an
        EmbedResult (its means; answered by its version unless `version`
        is given).
        """
        responses, single = self._embeddings_or_trajectories(
            model, embeddings, observations, actions, rewards, version,
            pb.ClassifyRequest, self._stub.Classify)
        rows = [c for r in responses for c in r.classifications]
        level_names = list(responses[0].level_names)
        result = ClassifyResult(
            model=responses[0].model_spec.name, version=responses[0].model_spec.version,
            level=np.array([c.level for c in rows], dtype=np.int32),
            level_name=[c.level_name for c in rows],
            probabilities=_matrix([c.probabilities for c in rows], len(level_names)),
            level_names=level_names)
        return drop_batch_axis(result, single, ("level", "level_name", "probabilities"))

    def predict_return(self, model, embeddings=None, observations=None, actions=None,
                       rewards=None, version=None):
        """Predicted return per embedding or trajectory (inputs as classify)."""
        responses, single = self._embeddings_or_trajectories(
            model, embeddings, observations, actions, rewards, version,
            pb.PredictReturnRequest, self._stub.PredictReturn)
        result = PredictReturnResult(
            model=responses[0].model_spec.name, version=responses[0].model_spec.version,
            returns=np.array([x for r in responses for x in r.returns], dtype=np.float32))
        return drop_batch_axis(result, single, ("returns",))

    def search(self, model, embeddings=None, k=10, observations=None, actions=None,
               rewards=None, version=None):
        """The k dataset trajectories nearest to each query (an embedding or
        a trajectory, inputs as classify), from the model's search index
        (FailedPreconditionError for a bundle without one)."""
        responses, single = self._embeddings_or_trajectories(
            model, embeddings, observations, actions, rewards, version,
            lambda **fields: pb.SearchRequest(k=k, **fields), self._stub.Search)
        neighbors = [[Neighbor(n.trajectory_id, n.distance, n.level, n.level_name,
                               n.episode_return, n.split) for n in result.neighbors]
                     for r in responses for result in r.results]
        first = responses[0]
        return SearchResult(
            model=first.model_spec.name, version=first.model_spec.version,
            neighbors=neighbors[0] if single else neighbors, index_kind=first.index_kind,
            index_size=first.index_size)

    # --- policy ---------------------------------------------------------

    def act(self, model, states, embedding, sample=False, seed=0, version=None):
        """Actions of the embedding-conditioned policy.

        states: one state 1-D or a batch (N, obs_dim); embedding: one for
        all states (1-D) or one per state (N, embedding_dim), raw posterior
        means, or an EmbedResult (answered by its version unless `version`
        is given). sample: a seeded sample of the policy instead of its
        deterministic action.
        """
        values, version = _pinned_version(embedding, version)
        states, single = inputs.rows(states, "states")
        values = np.asarray(values, dtype=np.float32)
        request = pb.ActRequest(model_spec=self._spec(model, version),
                                num_states=states.shape[0], sample=sample, seed=seed)
        request.states.extend(states.ravel().tolist())
        request.embeddings.extend(values.ravel().tolist())
        r = self._unary(self._stub.Act, request)
        result = ActResult(model=r.model_spec.name, version=r.model_spec.version,
                           actions=np.array(r.actions, dtype=np.float32).reshape(-1, r.act_dim))
        return drop_batch_axis(result, single, ("actions",))

    # --- streaming ------------------------------------------------------

    def stream(self, model, update_every=1, with_ood_score=False, version=0):
        """A StreamEmbed stream of a live trajectory (stream.py), to use as
        a context manager: an update every `update_every` steps and a final
        one on close."""
        return EmbedStream(self._stub, model, version, update_every, with_ood_score)

    # --- plumbing -------------------------------------------------------

    @staticmethod
    def _spec(model, version):
        return pb.ModelSpec(name=model, version=version)

    def _unary(self, method, request):
        try:
            return method(request, timeout=self._timeout)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e) from e

    def _limits_of(self, model):
        with self._limits_lock:
            limits = self._limits_by_model.get(model)
        return limits if limits is not None else self.metadata(model).limits

    def _in_calls(self, version, slices, make_request, method):
        """One call per slice; the calls after the first go to the version
        that answered it."""
        responses = []
        for part in slices:
            response = self._unary(method, make_request(version, part))
            version = response.model_spec.version
            responses.append(response)
        return responses

    def _split_trajectories(self, model, version, trajectories, base_bytes, make_request,
                            method):
        slices = [slice(0, len(trajectories))]
        if len(trajectories) > 1:
            slices = call_planner.plan_trajectories(trajectories, self._limits_of(model),
                                                    base_bytes)
        return self._in_calls(
            version, slices,
            lambda v, part: make_request(self._spec(model, v), trajectories[part]), method)

    def _embeddings_or_trajectories(self, model, embeddings, observations, actions, rewards,
                                    version, request_type, method):
        """The responses of a Classify, PredictReturn or Search over either
        input form (its oneof), split into calls, and whether the input was
        a single one. request_type(model_spec=, trajectories= | embeddings=)
        makes a request (the oneof members are named alike in all three)."""
        if (embeddings is None) == (observations is None and actions is None):
            raise ValueError("give either embeddings or observations and actions")
        if embeddings is None:
            trajectories, single = inputs.trajectories(observations, actions, rewards)
            version = 0 if version is None else version
            base = request_type(model_spec=self._spec(model, version)).ByteSize()
            return self._split_trajectories(
                model, version, trajectories, base,
                lambda spec, part: request_type(
                    model_spec=spec, trajectories=pb.TrajectoryList(trajectories=part)),
                method), single
        values, version = _pinned_version(embeddings, version)
        values, single = inputs.rows(values, "embeddings")
        slices = [slice(0, values.shape[0])]
        if values.shape[0] > 1:
            base = request_type(model_spec=self._spec(model, version)).ByteSize()
            slices = call_planner.plan_rows(values.shape[0], values.shape[1],
                                            self._limits_of(model), base)
        return self._in_calls(
            version, slices,
            lambda v, part: request_type(model_spec=self._spec(model, v),
                                         embeddings=inputs.embedding_list(values[part])),
            method), single
