"""Synthetic Hopper-sized inputs (obs_dim 11, act_dim 3, embedding_dim 4 in
the untrained bundles), reproducible from a seed."""
import numpy as np

OBS_DIM, ACT_DIM, EMBEDDING_DIM, LEVELS = 11, 3, 4, ["low", "medium", "expert"]


def trajectory(steps, seed):
    """(observations, actions): float32 arrays of steps x 11 and steps x 3."""
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(steps, OBS_DIM)).astype(np.float32),
            rng.uniform(-1, 1, size=(steps, ACT_DIM)).astype(np.float32))


def batch(lengths, seed=0):
    """(list of observations, list of actions) of trajectories of `lengths`."""
    pairs = [trajectory(n, seed * 1000 + i) for i, n in enumerate(lengths)]
    return [o for o, _ in pairs], [a for _, a in pairs]
