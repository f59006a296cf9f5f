"""TerrainError: every failed call of the client, with the gRPC status code and message."""

from __future__ import annotations

from typing import Optional

import grpc


class TerrainError(Exception):
    """A call to the terrain service failed.

    Attributes:
        code: the gRPC status code (``grpc.StatusCode.INVALID_ARGUMENT``, ...).
        message: the server's (or gRPC's) message, e.g. which limit was exceeded.
        method: the RPC that failed (``"QueryHeights"``, ``"Follow"``, ...).
    """

    def __init__(self, code: grpc.StatusCode, message: str, method: str = "") -> None:
        self.code = code
        self.message = message
        self.method = method
        where = f"{method}: " if method else ""
        super().__init__(f"{where}{code.name}: {message}")

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError, method: str = "") -> "TerrainError":
        """The TerrainError for a grpc.RpcError raised by a stub call."""
        code: Optional[grpc.StatusCode] = None
        message = str(error)
        if isinstance(error, grpc.Call):
            code = error.code()
            message = error.details() or ""
        return cls(code or grpc.StatusCode.UNKNOWN, message, method)
