"""The client side of StreamEmbed: a live trajectory whose steps are sent as
they happen, with the server's update read back whenever one is due (the
server answers the message that brings the step count to or past the next
multiple of update_every, and once more after close()).

  with client.stream("hopper", update_every=10) as stream:
      for obs, act in live_steps():
          update = stream.send(obs, act)  # a StreamUpdate, or None
      final = stream.close()              # the whole trajectory

The stream has no deadline: the server's idle timeout
(limits.stream_idle_timeout_seconds) bounds it. A server error (unknown
model, bad sizes, over a limit) reaches the client at the next read, so it
is raised by the send() that is due for an update, or by close(), as a
VteError subclass. Leaving the `with` block closes a stream still open (or
cancels it when the block raised). Not thread-safe: one caller's thread
sends and reads.
"""
import queue

import grpc
import numpy as np

from . import errors
from ._proto import vte_service_pb2 as pb
from .results import OodScores, StreamUpdate

_END = object()  # ends the request iterator: the client half-closes


def _steps(x, what):
    a = np.asarray(x, dtype=np.float32)
    if a.ndim == 1:
        return a[np.newaxis, :]
    if a.ndim != 2:
        raise ValueError("%s: expected one step (1-D) or steps x dim (2-D), got shape %s"
                         % (what, a.shape))
    return a


def update_from_proto(u):
    e, c = u.embedding, u.classification
    ood = None
    if e.HasField("ood"):
        ood = OodScores(np.float32(e.ood.score), np.float32(e.ood.calibration_quantile),
                        np.bool_(e.ood.beyond_p95), np.bool_(e.ood.beyond_p99))
    return StreamUpdate(
        model=u.model_spec.name, version=u.model_spec.version, steps=u.steps,
        mean=np.array(e.mean, dtype=np.float32),
        log_variance=np.array(e.log_variance, dtype=np.float32), ood=ood,
        level=c.level, level_name=c.level_name,
        probabilities=np.array(c.probabilities, dtype=np.float32),
        predicted_return=float(u.predicted_return), final=u.final)


class EmbedStream:
    """One open StreamEmbed call. Made by Client.stream()."""

    def __init__(self, stub, model, version, update_every, with_ood_score):
        self._update_every = update_every
        self._next_update = update_every
        self._steps = 0
        self._open = True
        self.updates = []  # every StreamUpdate received, the final one last
        self.final = None  # the final StreamUpdate once closed
        self._requests = queue.SimpleQueue()
        self._requests.put(pb.StreamEmbedRequest(
            model_spec=pb.ModelSpec(name=model, version=version),
            update_every=update_every, with_ood_score=with_ood_score))
        self._call = stub.StreamEmbed(iter(self._requests.get, _END))

    @property
    def steps(self):
        """Steps sent so far."""
        return self._steps

    def send(self, observations, actions):
        """Appends steps (one as 1-D arrays, several as 2-D) and returns the
        update they made due, or None."""
        if not self._open:
            raise RuntimeError("the stream is closed")
        obs, act = _steps(observations, "observations"), _steps(actions, "actions")
        if obs.shape[0] != act.shape[0]:
            raise ValueError("%d steps of observations, %d of actions" % (obs.shape[0], act.shape[0]))
        m = pb.StreamEmbedRequest(steps=obs.shape[0])
        m.observations.extend(obs.ravel().tolist())
        m.actions.extend(act.ravel().tolist())
        self._requests.put(m)
        self._steps += obs.shape[0]
        if self._steps < self._next_update:
            return None
        self._next_update = (self._steps // self._update_every + 1) * self._update_every
        try:
            update = update_from_proto(next(self._call))
        except StopIteration:
            self._finish()
            raise errors.error_for(grpc.StatusCode.INTERNAL, "the stream ended early") from None
        except grpc.RpcError as e:
            self._finish()
            raise errors.from_rpc_error(e) from e
        self.updates.append(update)
        return update

    def close(self):
        """Half-closes the stream and returns the final update (the whole
        trajectory); raises the server's error if it ended the stream
        otherwise. At most once."""
        if not self._open:
            raise RuntimeError("the stream is closed")
        self._finish()
        last = None
        try:
            for u in self._call:
                last = update_from_proto(u)
                self.updates.append(last)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e) from e
        if last is None or not last.final:
            raise errors.error_for(grpc.StatusCode.FAILED_PRECONDITION,
                                   "no final update (%d steps sent)" % self._steps)
        self.final = last
        return last

    def cancel(self):
        """Drops the stream (the server frees its state)."""
        if self._open:
            self._finish()
            self._call.cancel()

    def _finish(self):
        self._open = False
        self._requests.put(_END)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if not self._open:
            return False
        if exc_type is None:
            self.close()
        else:
            self.cancel()
        return False

    def __del__(self):
        # a stream dropped while open would hold the server's slot until
        # its idle timeout
        if getattr(self, "_open", False):
            self.cancel()
