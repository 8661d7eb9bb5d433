"""The results of Client calls: one small dataclass per RPC, each naming the
model and the version that answered (a hot reload can switch versions
between two calls; an embedding means something only to the version that
made it).

Batch convention: a call given one input (one trajectory as 2-D arrays, one
embedding or state as a 1-D array) answers with the batch axis dropped
(mean of shape (embedding_dim,), a scalar return); a call given a batch
answers with a leading axis of its size, in input order. Floats are
float32 and level indices int32, as on the wire.
"""
import dataclasses
from typing import List, Optional, Union

import numpy as np


@dataclasses.dataclass(frozen=True)
class ModelVersionStatus:
    version: int
    state: str  # "AVAILABLE" or "FAILED"
    error: str  # why the version was refused (FAILED only)


@dataclasses.dataclass(frozen=True)
class ModelSummary:
    name: str
    env_id: str
    latest_version: int  # what a call without a version gets (0 = none)
    versions: List[ModelVersionStatus]


@dataclasses.dataclass(frozen=True)
class ServingLimits:
    """What the server accepts per call (0 = not stated, does not bind)."""
    max_steps_per_trajectory: int
    max_trajectories_per_call: int
    max_states_per_call: int
    max_total_steps_per_call: int
    max_message_bytes: int
    max_search_k: int
    max_streams: int
    stream_idle_timeout_seconds: float


@dataclasses.dataclass(frozen=True)
class ModelMetadata:
    model: str
    version: int
    env_id: str
    obs_dim: int
    act_dim: int
    embedding_dim: int
    level_names: List[str]
    loaded_versions: List[int]
    limits: ServingLimits
    manifest: object  # vte.v1.ModelManifest message (vte_client._proto)


@dataclasses.dataclass(frozen=True, eq=False)
class OodScores:
    """Out-of-distribution scores (vte.v1.OodScore), one per trajectory."""
    score: np.ndarray  # float32; larger = further from the training data
    calibration_quantile: np.ndarray  # float32 in [0, 1]
    beyond_p95: np.ndarray  # bool
    beyond_p99: np.ndarray  # bool


@dataclasses.dataclass(frozen=True, eq=False)
class EmbedResult:
    model: str
    version: int
    mean: np.ndarray  # (N, embedding_dim) posterior means: the embeddings
    log_variance: np.ndarray  # (N, embedding_dim)
    ood: Optional[OodScores]  # with_ood_score only


@dataclasses.dataclass(frozen=True, eq=False)
class ClassifyResult:
    model: str
    version: int
    level: np.ndarray  # (N,) int32 indices into level_names
    level_name: Union[List[str], str]  # level_names[level]
    probabilities: np.ndarray  # (N, len(level_names)), rows sum to 1
    level_names: List[str]  # the model's levels


@dataclasses.dataclass(frozen=True, eq=False)
class PredictReturnResult:
    model: str
    version: int
    returns: np.ndarray  # (N,) predicted undiscounted returns


@dataclasses.dataclass(frozen=True, eq=False)
class ActResult:
    model: str
    version: int
    actions: np.ndarray  # (N, act_dim) in [-1, 1]


@dataclasses.dataclass(frozen=True)
class Neighbor:
    """One dataset trajectory of a model's search index (vte.v1.Neighbor)."""
    trajectory_id: int  # episode index in the index's dataset
    distance: float
    level: int  # -1 = none
    level_name: str
    episode_return: float
    split: int  # 0 = training episodes, 1 = held-out demonstrations


@dataclasses.dataclass(frozen=True, eq=False)
class SearchResult:
    model: str
    version: int
    neighbors: Union[List[List[Neighbor]], List[Neighbor]]  # per query, nearest first
    index_kind: str  # "exact" or "hnsw"
    index_size: int


@dataclasses.dataclass(frozen=True, eq=False)
class StreamUpdate:
    """One StreamEmbed update: the embedding of steps 0 .. steps-1."""
    model: str
    version: int
    steps: int
    mean: np.ndarray  # (embedding_dim,)
    log_variance: np.ndarray  # (embedding_dim,)
    ood: Optional[OodScores]  # scalars; with_ood_score only
    level: int
    level_name: str
    probabilities: np.ndarray  # (len(level_names),)
    predicted_return: float
    final: bool  # the update after close(): the whole trajectory


def drop_batch_axis(result, single, fields):
    """`result` with the first row of each of `fields` when `single`."""
    if not single:
        return result
    return dataclasses.replace(result, **{f: getattr(result, f)[0] for f in fields})
