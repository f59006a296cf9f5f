"""TerrainClient: the unary calls of terrain.v1.TerrainService and its health check."""

from __future__ import annotations

import time
import weakref
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple, TypeVar

import grpc

from ._stubs import health_pb2, health_pb2_grpc, terrain_pb2, terrain_pb2_grpc
from .columns import NO_TRIANGLE
from .errors import TerrainError
from .follower import Follower
from .security import TokenInterceptor, is_loopback_target
from .model import (Frame, HealthStatus, HeightResult, Point, SampledPath, TerrainInfo,
                    frame_proto, point_proto)

DEFAULT_TARGET = "127.0.0.1:50051"
SERVICE_NAME = "terrain.v1.TerrainService"

# Reconnect quickly after a server restart (gRPC's backoff starts at 1 s and grows to 120 s; the
# connect timeout, grpc.min_reconnect_backoff_ms, stays gRPC's 20 s) and accept large answers (a
# SamplePath of 100,000 samples is over gRPC's default 4 MiB).
DEFAULT_CHANNEL_OPTIONS: Tuple[Tuple[str, Any], ...] = (
    ("grpc.initial_reconnect_backoff_ms", 100),
    ("grpc.max_reconnect_backoff_ms", 2000),
    ("grpc.max_receive_message_length", 256 << 20),
)

T = TypeVar("T")


class TerrainClient:
    """A connection to a tf-server (terrain.v1.TerrainService).

    Args:
        target: the server's ``host:port``.
        timeout: deadline of every unary call in seconds (None: no deadline). Follow streams
            have none.
        channel: use this channel instead of opening one (then ``target``, ``options`` and
            ``credentials`` are ignored, and close() leaves it open).
        options: gRPC channel options, added to (and overriding) DEFAULT_CHANNEL_OPTIONS.
        credentials: channel credentials for TLS (``tls_credentials(...)``); None: plaintext.
        token: a bearer token, sent on every call (the server's ``--tokens``).
        server_name: the name the server's certificate must carry, if not the target's host.
        insecure: allow the token over plaintext to a target that is not loopback.

    Every call raises TerrainError (with the gRPC status code and message) when it fails.
    Usable as a context manager; thread-safe.
    """

    def __init__(self, target: str = DEFAULT_TARGET, timeout: Optional[float] = 10.0, *,
                 channel: Optional[grpc.Channel] = None,
                 options: Sequence[Tuple[str, Any]] = (),
                 credentials: Optional[grpc.ChannelCredentials] = None,
                 token: Optional[str] = None, server_name: Optional[str] = None,
                 insecure: bool = False) -> None:
        self.target = target
        self.timeout = timeout
        self._owns_channel = channel is None
        if channel is None:
            if token and credentials is None and not insecure and not is_loopback_target(target):
                raise ValueError(f"a token would go to {target} in plaintext: give TLS "
                                 "credentials, or insecure=True to allow it")
            merged = dict(DEFAULT_CHANNEL_OPTIONS)
            if server_name:
                merged["grpc.ssl_target_name_override"] = server_name
            merged.update(dict(options))
            opts = list(merged.items())
            channel = (grpc.secure_channel(target, credentials, opts) if credentials
                       else grpc.insecure_channel(target, opts))
            if token:
                channel = grpc.intercept_channel(channel, TokenInterceptor(token))
        self._channel = channel
        self._stub = terrain_pb2_grpc.TerrainServiceStub(channel)
        self._admin = terrain_pb2_grpc.TerrainAdminStub(channel)
        self._health = health_pb2_grpc.HealthStub(channel)
        self._max_batch: Optional[int] = None  # the server's max_batch_updates, once asked
        # The highest terrain version answered, by dataset (a call's first; "" the default):
        # sent as min_terrain_version, so another replica never answers from older ground.
        self.terrain_versions: Dict[str, int] = {}
        self._followers: "weakref.WeakSet[Follower]" = weakref.WeakSet()

    @property
    def channel(self) -> grpc.Channel:
        return self._channel

    @property
    def stub(self) -> "terrain_pb2_grpc.TerrainServiceStub":
        """The generated stub, for anything this class does not wrap."""
        return self._stub

    def _call(self, method: str, fn: Callable[..., T], request: Any,
              timeout: Optional[float] = None, wait_for_ready: bool = False) -> T:
        versioned = hasattr(request, "min_terrain_version")
        if versioned:  # a replica behind the client's floor answers UNAVAILABLE
            dataset = request.dataset if hasattr(request, "dataset") else (
                request.datasets[0] if request.datasets else "")
            request.min_terrain_version = self.terrain_versions.get(dataset, 0)
        try:
            response = fn(request, timeout=self.timeout if timeout is None else timeout,
                          wait_for_ready=wait_for_ready)
        except grpc.RpcError as error:
            raise TerrainError.from_rpc_error(error, method) from None
        if versioned:
            self.terrain_versions[dataset] = max(self.terrain_versions.get(dataset, 0),
                                                 response.terrain_version)
        return response

    def info(self, dataset: Optional[str] = None) -> TerrainInfo:
        """GetTerrainInfo of `dataset` (None: the server's default): bounds, CRS, counts, the
        locator, the pack's identity, limits, and the names of every dataset served."""
        response = self._call("GetTerrainInfo", self._stub.GetTerrainInfo,
                              terrain_pb2.GetTerrainInfoRequest(dataset=dataset or ""))
        return TerrainInfo.from_proto(response)

    def reload(self) -> "terrain_pb2.ReloadResponse":
        """TerrainAdmin.Reload: the server rereads its datasets (an admin token, or a server
        without tokens on this machine). Returns what changed (added, removed, replaced)."""
        return self._call("Reload", self._admin.Reload, terrain_pb2.ReloadRequest())

    def _batch_limit(self) -> int:
        if self._max_batch is None:
            self._max_batch = max(1, self.info().max_batch_updates)
        return self._max_batch

    def _query(self, points: Sequence[Point], frame: Frame,
               datasets: Sequence[str]) -> List["terrain_pb2.HeightResult"]:
        """QueryHeights in batches of the server's max_batch_updates (asked once)."""
        frame_message = frame_proto(frame)
        limit = self._batch_limit()
        results: List[terrain_pb2.HeightResult] = []
        for start in range(0, len(points), limit):
            request = terrain_pb2.QueryHeightsRequest(
                points=[point_proto(p) for p in points[start:start + limit]],
                datasets=list(datasets))
            if frame_message is not None:
                request.frame.CopyFrom(frame_message)
            results.extend(self._call("QueryHeights", self._stub.QueryHeights, request).results)
        return results

    def query_heights(self, points: Iterable[Point], *, frame: Frame = None,
                      datasets: Sequence[str] = ()) -> List[HeightResult]:
        """QueryHeights: the ground at each (x, y), one result per point, in order.

        ``frame``: what the points are in (None: the terrain's source CRS; "EPSG:4326" for
        longitude/latitude; a LocalFrame). ``datasets``: each point from the first of them with
        ground there (empty: the default dataset); then each result names its dataset when
        several were given. Any number of points: they go in batches of the server's
        max_batch_updates. Per-point problems are statuses (OUTSIDE, INVALID_POSITION).
        """
        return [HeightResult.from_proto(r)
                for r in self._query(list(points), frame, datasets)]

    def query_heights_array(self, xy: Any, *, frame: Frame = None,
                            datasets: Sequence[str] = (), normals: bool = True) -> Dict[str, Any]:
        """QueryHeights for an (n, 2) array of positions, sent and answered as packed columns
        (QueryHeightsRequest.columns): numpy arrays "height" (NaN where there is no ground),
        "status" (LocateStatus values), "triangle" (-1 where none) and "tests"; with
        ``normals``, "normal" (n, 3; zeros where there is no triangle) and "slope_degrees"
        (NaN where there is no triangle); "dataset" (strings) when several datasets were given.
        Any number of points, in batches of max_batch_updates. Needs numpy."""
        import numpy as np  # only this method needs it

        points = np.asarray(xy, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError(f"xy must have shape (n, 2), not {points.shape}")
        frame_message = frame_proto(frame)
        limit = self._batch_limit()
        parts: List["terrain_pb2.GroundColumns"] = []
        for start in range(0, len(points), limit):
            chunk = points[start:start + limit]
            request = terrain_pb2.QueryHeightsRequest(datasets=list(datasets),
                                                      with_normals=normals)
            request.columns.x.extend(chunk[:, 0].tolist())
            request.columns.y.extend(chunk[:, 1].tolist())
            if frame_message is not None:
                request.frame.CopyFrom(frame_message)
            parts.append(self._call("QueryHeights", self._stub.QueryHeights, request).columns)

        def column(name: str, dtype: Any) -> Any:
            if not parts:
                return np.zeros(0, dtype=dtype)
            return np.concatenate([np.array(getattr(p, name), dtype=dtype) for p in parts])

        triangle = column("triangle", np.int64)
        triangle[triangle == NO_TRIANGLE] = -1
        columns: Dict[str, Any] = {
            "height": column("height", np.float64),
            "status": column("status", np.int32),
            "triangle": triangle,
            "tests": column("tests", np.int32),
        }
        if normals:
            normal = np.stack([column("normal_x", np.float64), column("normal_y", np.float64),
                               column("normal_z", np.float64)], axis=1)
            columns["normal"] = normal
            with np.errstate(invalid="ignore"):
                slope = np.degrees(np.arccos(np.clip(normal[:, 2], -1.0, 1.0)))
            slope[triangle < 0] = np.nan
            columns["slope_degrees"] = slope
        if len(datasets) > 1:
            names = np.array(list(datasets), dtype=object)
            columns["dataset"] = names[column("dataset_index", np.int64)]
        return columns

    def sample_path(self, points: Iterable[Point], spacing: float, *, frame: Frame = None,
                    dataset: Optional[str] = None) -> SampledPath:
        """SamplePath: heights along the polyline through `points` every `spacing` (metres in a
        geographic frame, along the geodesic; else the frame's plan units) and at its end,
        walked as an entity would: it stops at the first blocked triangle.

        An empty polyline, spacing <= 0 or more than TerrainInfo.max_path_samples samples raise
        TerrainError(INVALID_ARGUMENT).
        """
        request = terrain_pb2.SamplePathRequest(vertices=[point_proto(p) for p in points],
                                                spacing=float(spacing), dataset=dataset or "")
        frame_message = frame_proto(frame)
        if frame_message is not None:
            request.frame.CopyFrom(frame_message)
        return SampledPath.from_proto(
            self._call("SamplePath", self._stub.SamplePath, request))

    def health(self, service: str = SERVICE_NAME, timeout: Optional[float] = None,
               wait_for_ready: bool = False) -> HealthStatus:
        """grpc.health.v1 Check of `service` ("" for the whole server). An unknown service
        raises TerrainError(NOT_FOUND); an unreachable server TerrainError(UNAVAILABLE), or
        with wait_for_ready, DEADLINE_EXCEEDED once `timeout` (default: the client's) passes
        without a connection."""
        response = self._call("Health.Check", self._health.Check,
                              health_pb2.HealthCheckRequest(service=service), timeout,
                              wait_for_ready)
        try:
            return HealthStatus(response.status)
        except ValueError:
            return HealthStatus.UNKNOWN

    def wait_until_serving(self, timeout: float = 10.0, service: str = SERVICE_NAME) -> None:
        """Polls health() until it says SERVING; TerrainError(DEADLINE_EXCEEDED) after
        `timeout` seconds (with the last status or error in the message). Each check waits for
        the channel to connect (wait_for_ready), so a server that is still starting is seen as
        soon as it listens."""
        deadline = time.monotonic() + timeout
        last = "no answer"
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TerrainError(grpc.StatusCode.DEADLINE_EXCEEDED,
                                   f"{self.target} not SERVING after {timeout} s ({last})",
                                   "Health.Check")
            try:
                status = self.health(service, timeout=min(remaining, 1.0), wait_for_ready=True)
                if status == HealthStatus.SERVING:
                    return
                last = status.name
            except TerrainError as error:
                last = str(error)
            time.sleep(min(0.05, max(remaining, 0)))

    def follower(self, **kwargs: Any) -> Follower:
        """A Follower (a Follow stream) on this client; kwargs go to Follower()."""
        return Follower(self, **kwargs)

    def _register(self, follower: Follower) -> None:
        self._followers.add(follower)

    def close(self) -> None:
        """Cancels the streams of this client's followers still open, then closes the channel
        (when this client opened it)."""
        for follower in list(self._followers):
            follower.close(timeout=0)
        if self._owns_channel:
            self._channel.close()

    def __enter__(self) -> "TerrainClient":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
