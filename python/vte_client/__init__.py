"""Python client of the VTE inference service (vte.v1.VteService).

  import vte_client
  with vte_client.Client("localhost:8500") as client:
      e = client.embed("hopper", observations, actions)   # EmbedResult
      a = client.act("hopper", state, e)                  # ActResult, e's version

See client.py for the calls, results.py for what they return and
errors.py for the exceptions. The gRPC stubs (vte_client._proto) are
generated from proto/ when the package is built (generate_stubs.py).
"""
import pkgutil

# the generated stubs may sit in another folder on sys.path holding a
# vte_client/_proto (the CMake build tree); pip installs put them here
__path__ = pkgutil.extend_path(__path__, __name__)

from .client import Client, channel_credentials  # noqa: E402
from .errors import (DeadlineExceededError, FailedPreconditionError,  # noqa: E402
                     InvalidArgumentError, NotFoundError, PermissionDeniedError,
                     ResourceExhaustedError, UnavailableError, VteError)
from .results import (ActResult, ClassifyResult, EmbedResult, ModelMetadata,  # noqa: E402
                      ModelSummary, ModelVersionStatus, Neighbor, OodScores,
                      PredictReturnResult, SearchResult, ServingLimits, StreamUpdate)
from .stream import EmbedStream  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "Client", "channel_credentials", "EmbedStream",
    "VteError", "InvalidArgumentError", "NotFoundError", "ResourceExhaustedError",
    "FailedPreconditionError", "UnavailableError", "PermissionDeniedError",
    "DeadlineExceededError",
    "ActResult", "ClassifyResult", "EmbedResult", "ModelMetadata", "ModelSummary",
    "ModelVersionStatus", "Neighbor", "OodScores", "PredictReturnResult", "SearchResult",
    "ServingLimits", "StreamUpdate",
]
