"""When a client tries again: the same table as the C++ client's (client/include/terrain/client/
retry_policy.h); tests/client/retry_cases.txt holds the cases both are tested against.

Retried after a backoff: UNAVAILABLE, CANCELLED, ABORTED, UNKNOWN, INTERNAL, DEADLINE_EXCEEDED,
and RESOURCE_EXHAUSTED when the server sent the trailer ``grpc-retry-pushback-ms`` (a full server,
a rate limit): then after at least that long. Every other status means the request itself is
wrong, and sending it again cannot succeed.
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import grpc

RETRY_PUSHBACK_TRAILER = "grpc-retry-pushback-ms"

RETRIED_CODES = frozenset({
    grpc.StatusCode.UNAVAILABLE,  # connection lost, server restarting, draining, idle stream
    grpc.StatusCode.CANCELLED,  # cancelled by the server (shutdown, write timeout), not by us
    grpc.StatusCode.ABORTED,
    grpc.StatusCode.UNKNOWN,  # a proxy's upstream died mid-stream (RST_STREAM)
    grpc.StatusCode.INTERNAL,
    grpc.StatusCode.DEADLINE_EXCEEDED,
})


def advise_retry(code: grpc.StatusCode, pushback_s: Optional[float]) -> Tuple[bool, float]:
    """Whether to try again after a call ended with `code`, and the least wait in seconds
    (the server's pushback, or 0)."""
    if code in RETRIED_CODES:
        return True, pushback_s or 0.0
    if code == grpc.StatusCode.RESOURCE_EXHAUSTED and pushback_s is not None:
        return True, pushback_s
    return False, 0.0


def retry_pushback(trailing_metadata: Optional[Sequence[Tuple[str, object]]]) -> Optional[float]:
    """The server's pushback in seconds from a call's trailing metadata; None when it sent none
    or a malformed one (gRPC's retry design: that means do not retry)."""
    for key, value in trailing_metadata or ():
        if key == RETRY_PUSHBACK_TRAILER:
            text = value.decode() if isinstance(value, bytes) else str(value)
            if text.isdigit():
                return int(text) / 1000.0
            return None
    return None
