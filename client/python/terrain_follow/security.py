"""Transport security and identity for TerrainClient: TLS (optionally with a client
certificate, for mTLS) and a bearer token sent as ``authorization: Bearer TOKEN`` metadata."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, NamedTuple, Optional, Union

import grpc

PathLike = Union[str, Path]


def tls_credentials(ca_file: Optional[PathLike] = None, cert_file: Optional[PathLike] = None,
                    key_file: Optional[PathLike] = None) -> grpc.ChannelCredentials:
    """TLS channel credentials: trust `ca_file` (PEM; None: the system's roots) and present
    `cert_file` with `key_file` when given (mTLS). Raises ValueError for a certificate without
    its key, OSError for a file that cannot be read."""
    if (cert_file is None) != (key_file is None):
        raise ValueError("a client certificate needs its key, and a key its certificate")
    read = lambda path: Path(path).read_bytes() if path is not None else None  # noqa: E731
    return grpc.ssl_channel_credentials(root_certificates=read(ca_file),
                                        private_key=read(key_file),
                                        certificate_chain=read(cert_file))


def is_loopback_target(target: str) -> bool:
    """Whether `target` ("host:port", "dns:///host:port", "unix:...") names this machine only."""
    if target.startswith(("unix:", "unix-abstract:")):
        return True
    host = target.split(":///", 1)[-1]
    if host.startswith(("ipv4:", "ipv6:")):
        host = host[5:]
    if host.startswith("["):
        host = host[1:host.find("]")]
    elif ":" in host:
        host = host.rsplit(":", 1)[0]
    return host in ("localhost", "::1") or host.startswith("127.")


class _CallDetails(NamedTuple):
    method: str
    timeout: Optional[float]
    metadata: Any
    credentials: Any
    wait_for_ready: Any
    compression: Any


class TokenInterceptor(grpc.UnaryUnaryClientInterceptor, grpc.StreamStreamClientInterceptor):
    """Adds the bearer token to every unary and bidirectional call. An interceptor rather than
    call credentials: gRPC sends those over TLS only, and a token on loopback plaintext is
    allowed."""

    def __init__(self, token: str) -> None:
        self._header = ("authorization", f"Bearer {token}")

    def _with_token(self, details: grpc.ClientCallDetails) -> grpc.ClientCallDetails:
        metadata = list(details.metadata or ()) + [self._header]
        return _CallDetails(details.method, details.timeout, metadata, details.credentials,
                            getattr(details, "wait_for_ready", None),
                            getattr(details, "compression", None))

    def intercept_unary_unary(self, continuation: Callable, details: grpc.ClientCallDetails,
                              request: Any) -> Any:
        return continuation(self._with_token(details), request)

    def intercept_stream_stream(self, continuation: Callable, details: grpc.ClientCallDetails,
                                request_iterator: Any) -> Any:
        return continuation(self._with_token(details), request_iterator)
