"""numpy inputs -> request messages, with the structural checks the client
makes before sending (ValueError): array ranks, and observations, actions
and rewards agreeing on each trajectory's number of steps. Sizes against
the model's dims, finiteness and limits are the server's to check.

Input forms:
  trajectories  one as 2-D arrays (steps x obs_dim, steps x act_dim, rewards
                of shape (steps,)); a batch as lists (or tuples) of those,
                or as 3-D arrays (N x steps x dim, rewards N x steps)
  embeddings    one as a 1-D array (embedding_dim,), a batch as 2-D (N, dim)
  states        one as a 1-D array (obs_dim,), a batch as 2-D (N, obs_dim)
"""
import numpy as np

from ._proto import vte_service_pb2 as pb


def _float_rows(x, what):
    a = np.asarray(x, dtype=np.float32)
    if a.ndim != 2:
        raise ValueError("%s: expected a 2-D array (steps x dim), got shape %s" % (what, a.shape))
    return a


def _as_batch(x, what):
    """(list of per-trajectory arrays, single) for one of the forms above."""
    if isinstance(x, (list, tuple)):
        return list(x), False
    a = np.asarray(x, dtype=np.float32)
    if a.ndim == 2:
        return [a], True
    if a.ndim == 3:
        return list(a), False
    raise ValueError("%s: expected one trajectory as a 2-D array, or a batch as a list "
                     "of them or a 3-D array; got shape %s" % (what, a.shape))


def trajectories(observations, actions, rewards=None):
    """(list of vte.v1.Trajectory, single)."""
    obs, single = _as_batch(observations, "observations")
    act, act_single = _as_batch(actions, "actions")
    if single != act_single or len(obs) != len(act):
        raise ValueError("observations and actions: %d and %d trajectories" % (len(obs), len(act)))
    if not obs:
        raise ValueError("observations: no trajectory")
    if rewards is None:
        rew = [None] * len(obs)
    elif single:
        rew = [rewards]
    else:
        rew = list(rewards)
        if len(rew) != len(obs):
            raise ValueError("rewards: %d trajectories, observations %d" % (len(rew), len(obs)))
    out = []
    for i, (o, a, r) in enumerate(zip(obs, act, rew)):
        o = _float_rows(o, "observations[%d]" % i)
        a = _float_rows(a, "actions[%d]" % i)
        if o.shape[0] != a.shape[0]:
            raise ValueError("trajectory %d: %d steps of observations, %d of actions"
                             % (i, o.shape[0], a.shape[0]))
        t = pb.Trajectory(steps=o.shape[0])
        t.observations.extend(o.ravel().tolist())
        t.actions.extend(a.ravel().tolist())
        if r is not None:
            r = np.asarray(r, dtype=np.float32)
            if r.shape != (o.shape[0],):
                raise ValueError("rewards[%d]: shape %s, expected (%d,) (one per step)"
                                 % (i, r.shape, o.shape[0]))
            t.rewards.extend(r.tolist())
        out.append(t)
    return out, single


def rows(x, what):
    """(2-D float32 array, single) for one row as 1-D or a batch as 2-D."""
    a = np.asarray(x, dtype=np.float32)
    if a.ndim == 1:
        return a[np.newaxis, :], True
    if a.ndim == 2:
        if a.shape[0] == 0:
            raise ValueError("%s: no rows" % what)
        return a, False
    raise ValueError("%s: expected a 1-D array (one) or a 2-D array (a batch), got shape %s"
                     % (what, a.shape))


def embedding_list(values):
    """vte.v1.EmbeddingList of the rows of a 2-D array."""
    m = pb.EmbeddingList(count=values.shape[0])
    m.values.extend(values.ravel().tolist())
    return m
