"""Typed exceptions for the gRPC status codes vte-server answers with
(proto/vte/v1/vte_service.proto, "Errors use the canonical gRPC codes").

Every failed call raises a VteError subclass carrying the server's message
(which names the offending field) and the grpc.StatusCode; a code without
its own class (INTERNAL, UNKNOWN, CANCELLED, ...) raises VteError itself.
Errors the client finds before sending anything (an array of the wrong
rank, trajectories whose observations and actions disagree on the number
of steps) are ValueError, not VteError.
"""
import grpc


class VteError(Exception):
    """A call vte-server (or gRPC on its way) answered with a non-OK status.

    Attributes:
      code: the grpc.StatusCode.
      message: the status message, as the server wrote it.
    """

    def __init__(self, message, code=grpc.StatusCode.UNKNOWN):
        super().__init__(message)
        self.message = message
        self.code = code

    def __str__(self):
        return "%s: %s" % (self.code.name, self.message)


class InvalidArgumentError(VteError):
    """Malformed input: wrong sizes or dims, NaN or infinity, no steps, no input."""


class NotFoundError(VteError):
    """An unknown model, or a version the server has not loaded."""


class ResourceExhaustedError(VteError):
    """Over a server limit, or the inference queue is full (retry with back-off)."""


class FailedPreconditionError(VteError):
    """The model cannot answer this call (e.g. no policy, no search index, no
    out-of-distribution calibration)."""


class UnavailableError(VteError):
    """The server is draining, or cannot be reached."""


class PermissionDeniedError(VteError):
    """The caller may not make this call."""


class DeadlineExceededError(VteError):
    """The call's deadline (Client timeout) passed before it was answered."""


_BY_CODE = {
    grpc.StatusCode.INVALID_ARGUMENT: InvalidArgumentError,
    grpc.StatusCode.NOT_FOUND: NotFoundError,
    grpc.StatusCode.RESOURCE_EXHAUSTED: ResourceExhaustedError,
    grpc.StatusCode.FAILED_PRECONDITION: FailedPreconditionError,
    grpc.StatusCode.UNAVAILABLE: UnavailableError,
    grpc.StatusCode.PERMISSION_DENIED: PermissionDeniedError,
    grpc.StatusCode.DEADLINE_EXCEEDED: DeadlineExceededError,
}


def error_for(code, message):
    """The VteError subclass instance for a status code and message."""
    return _BY_CODE.get(code, VteError)(message, code)


def from_rpc_error(error):
    """The VteError for a grpc.RpcError raised by a call (a grpc.Call)."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else str(error)
    return error_for(code or grpc.StatusCode.UNKNOWN, details or "")
