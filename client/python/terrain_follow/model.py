"""Plain Python values for what the service answers (no protobuf types in the public API).

Frames and units are the service's: plan positions in the served terrain's source CRS, heights
in its vertical unit (see ``TerrainInfo``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, fields
from typing import List, NamedTuple, Optional, Tuple, Union

from ._stubs import health_pb2, terrain_pb2

Point = Tuple[float, float]
"""A plan position (x, y) in the served terrain's source CRS."""


class LocateStatus(enum.IntEnum):
    """terrain.v1.LocateStatus: what the service found at a position."""

    UNSPECIFIED = terrain_pb2.LOCATE_STATUS_UNSPECIFIED
    OK = terrain_pb2.LOCATE_STATUS_OK  # the ground was found
    OUTSIDE = terrain_pb2.LOCATE_STATUS_OUTSIDE  # not over the terrain
    BLOCKED = terrain_pb2.LOCATE_STATUS_BLOCKED  # the move enters or crosses a blocked triangle
    INVALID_POSITION = terrain_pb2.LOCATE_STATUS_INVALID_POSITION  # NaN or infinite coordinate
    NODATA = terrain_pb2.LOCATE_STATUS_NODATA  # inside the dataset's extent, no data there


class HealthStatus(enum.IntEnum):
    """grpc.health.v1.HealthCheckResponse.ServingStatus."""

    UNKNOWN = health_pb2.HealthCheckResponse.UNKNOWN
    SERVING = health_pb2.HealthCheckResponse.SERVING
    NOT_SERVING = health_pb2.HealthCheckResponse.NOT_SERVING
    SERVICE_UNKNOWN = health_pb2.HealthCheckResponse.SERVICE_UNKNOWN


class TriangleRef(NamedTuple):
    """One triangle of one terrain build (pack_id is TerrainInfo.pack_id), named by an answer of
    terrain version `terrain_version` (the hint's salt: an edit of the triangle after it makes
    the server locate the entity afresh instead)."""

    pack_id: int
    triangle: int
    terrain_version: int = 0

    @classmethod
    def from_proto(cls, m: "terrain_pb2.TriangleRef") -> "TriangleRef":
        return cls(m.pack_id, m.triangle, m.terrain_version)

    def to_proto(self) -> "terrain_pb2.TriangleRef":
        return terrain_pb2.TriangleRef(pack_id=self.pack_id, triangle=self.triangle,
                                       terrain_version=self.terrain_version)


class Vector3(NamedTuple):
    """A unit direction in the source CRS's axes, z up."""

    x: float
    y: float
    z: float


def _triangle(message, field: str = "triangle") -> Optional[TriangleRef]:
    return TriangleRef.from_proto(getattr(message, field)) if message.HasField(field) else None


def _normal(message) -> Optional[Vector3]:
    if not message.HasField("normal"):
        return None
    return Vector3(message.normal.x, message.normal.y, message.normal.z)


def _status(value: int) -> LocateStatus:
    try:
        return LocateStatus(value)
    except ValueError:  # a status newer than this client
        return LocateStatus.UNSPECIFIED


@dataclass(frozen=True)
class HeightResult:
    """The ground at one point (QueryHeights). Height is NaN unless status is OK."""

    status: LocateStatus
    height: float
    triangle: Optional[TriangleRef]
    normal: Optional[Vector3]
    slope_degrees: float
    tests: int  # point-in-triangle tests the answer cost
    dataset: str = ""  # the dataset that answered, when the query named several

    @property
    def ok(self) -> bool:
        return self.status == LocateStatus.OK

    @classmethod
    def from_proto(cls, m: "terrain_pb2.HeightResult") -> "HeightResult":
        return cls(_status(m.status), m.height, _triangle(m), _normal(m), m.slope_degrees,
                   m.tests, m.dataset)


@dataclass(frozen=True)
class Footprint:
    """Where a body touches the ground, metres in its own frame (x forward along its heading, y
    to its left): contact points (wheels, feet: one, or three to TerrainInfo.max_body_contacts
    around the origin), or a disk's radius (an avatar's cylinder; projected terrain only)."""

    contacts: Tuple[Point, ...] = ()
    radius: float = 0.0

    def to_proto(self) -> "terrain_pb2.Footprint":
        message = terrain_pb2.Footprint(radius=self.radius)
        for x, y in self.contacts:
            message.contacts.add(x=x, y=y)
        return message


@dataclass(frozen=True)
class ContactGround:
    """The ground under one contact of a body (a disk: under its centre)."""

    status: LocateStatus
    height: float  # NaN without ground
    triangle: Optional[TriangleRef]
    position: Point  # where it stands (BLOCKED: where its path stopped), in the stream's frame
    tests: int


@dataclass(frozen=True)
class BodyPose:
    """How a rigid body rests: on the plane through three contacts lowest at its origin."""

    height: float  # of the origin
    normal: Vector3
    pitch: float  # radians, > 0 nose up
    roll: float  # radians, > 0 left side higher
    supports: Tuple[int, int, int]  # the contacts it rests on
    clearance: float  # metres under the contact that hangs highest


@dataclass(frozen=True)
class DiskGround:
    """The highest ground under a disk, and where."""

    height: float
    position: Point
    triangle: Optional[TriangleRef]
    triangles: int  # the triangles the disk overlaps


@dataclass(frozen=True)
class BodyResult:
    """What a body's update answers beside EntityResult's fields."""

    contacts: Tuple[ContactGround, ...]
    pose: Optional[BodyPose]
    highest: Optional[DiskGround]
    blocked_contact: Optional[int]  # BLOCKED: the first contact whose path met one
    session_units: int  # sessions' worth of memory the body holds on the server

    @classmethod
    def from_proto(cls, m: "terrain_pb2.BodyResult") -> "BodyResult":
        contacts = tuple(
            ContactGround(_status(c.status), c.height, _triangle(c), (c.position.x, c.position.y),
                          c.tests) for c in m.contacts)
        pose = None
        if m.HasField("pose"):
            p = m.pose
            pose = BodyPose(p.height, Vector3(p.normal.x, p.normal.y, p.normal.z), p.pitch,
                            p.roll, tuple(p.supports), p.clearance)  # type: ignore[arg-type]
        highest = None
        if m.HasField("highest"):
            d = m.highest
            highest = DiskGround(d.height, (d.position.x, d.position.y), _triangle(d),
                                 d.triangles)
        blocked = m.blocked_contact if m.HasField("blocked_contact") else None
        return cls(contacts, pose, highest, blocked, m.session_units)


@dataclass(frozen=True)
class EntityResult:
    """The ground under one entity after one update (Follow).

    OK: height, triangle and normal at ``position``. BLOCKED: ``position`` is where the path met
    the blocked triangle (the entity stays there), ``triangle`` the last allowed one. Otherwise
    height is NaN and triangle None.
    """

    entity_id: int
    sequence: int
    status: LocateStatus
    height: float
    triangle: Optional[TriangleRef]
    normal: Optional[Vector3]
    slope_degrees: float
    tests: int
    position: Point
    # A body's update (Follower.declare_body): its contacts, pose and highest ground; the fields
    # above then describe the body (OK: its pose's height and normal).
    body: Optional[BodyResult] = None

    @property
    def ok(self) -> bool:
        return self.status == LocateStatus.OK

    @classmethod
    def from_proto(cls, m: "terrain_pb2.EntityResult") -> "EntityResult":
        body = BodyResult.from_proto(m.body) if m.HasField("body") else None
        return cls(m.entity_id, m.sequence, _status(m.status), m.height, _triangle(m),
                   _normal(m), m.slope_degrees, m.tests, (m.position.x, m.position.y), body)


@dataclass(frozen=True)
class PathSample:
    """One sample of a profile (SamplePath)."""

    distance: float  # along the polyline from its first vertex
    position: Point  # where the sample was taken (BLOCKED: where the path stopped)
    status: LocateStatus
    height: float  # NaN when there is no ground
    triangle: Optional[TriangleRef]

    @classmethod
    def from_proto(cls, m: "terrain_pb2.PathSample") -> "PathSample":
        return cls(m.distance, (m.position.x, m.position.y), _status(m.status), m.height,
                   _triangle(m))


@dataclass(frozen=True)
class SampledPath:
    """A profile: a sample at distance 0, every `spacing` after it and at the end."""

    samples: List[PathSample]
    blocked: bool  # the profile stopped at a blocked triangle (the last sample is BLOCKED)
    length: float  # the polyline's plan length

    @classmethod
    def from_proto(cls, m: "terrain_pb2.SamplePathResponse") -> "SampledPath":
        return cls([PathSample.from_proto(s) for s in m.samples], m.blocked, m.length)


@dataclass(frozen=True)
class TerrainInfo:
    """GetTerrainInfo: what is served and the limits a client must respect (see the proto)."""

    pack_id: int
    pack_format_version: int
    source_name: str
    source_checksum: int
    crs_wkt: str
    epsg: int
    crs_name: str
    geographic: bool
    horizontal_unit: str
    vertical_unit: str
    min_x: float
    min_y: float
    max_x: float
    max_y: float
    vertex_count: int
    triangle_count: int
    surface_triangle_count: int
    shard_count: int
    mean_edge_length: float
    has_blocked: bool
    locator: str
    max_batch_updates: int  # points per QueryHeights, updates per Follower.send
    max_entities_per_stream: int
    max_message_bytes: int
    idle_session_seconds: int
    max_path_samples: int
    session_bytes: int
    dataset: str = ""  # the dataset described
    datasets: Tuple[str, ...] = ()  # every dataset served, by name
    default_dataset: str = ""
    catalogue_generation: int = 0  # one more per reload that changed something
    vertical_datum: str = ""  # "EGM96 height", ...; "" when the source does not say
    layout: str = ""  # "mesh" or "grid" (a raster's samples alone; triangle ids from cells)
    max_body_contacts: int = 0  # a body's footprint (Follower.declare_body): contacts at most
    max_body_extent: float = 0.0  # metres from its origin to a contact, or its disk's radius

    @property
    def bounds(self) -> Tuple[float, float, float, float]:
        """(min_x, min_y, max_x, max_y)."""
        return (self.min_x, self.min_y, self.max_x, self.max_y)

    def contains(self, x: float, y: float) -> bool:
        """Whether (x, y) lies in the bounds (not necessarily over a triangle)."""
        return self.min_x <= x <= self.max_x and self.min_y <= y <= self.max_y

    @classmethod
    def from_proto(cls, m: "terrain_pb2.GetTerrainInfoResponse") -> "TerrainInfo":
        derived = {"datasets", "default_dataset"}
        values = {f.name: getattr(m, f.name) for f in fields(cls) if f.name not in derived}
        values["datasets"] = tuple(d.name for d in m.datasets)
        values["default_dataset"] = next((d.name for d in m.datasets if d.is_default), "")
        return cls(**values)


class LocalFrame(NamedTuple):
    """A local east-north-up frame in metres about an origin (WGS 84 degrees; height in the
    terrain's vertical datum): what a VR world uses. See terrain.v1.LocalFrame."""

    longitude: float
    latitude: float
    height: float = 0.0


# A request's frame: None (the terrain's source CRS), a CRS string ("EPSG:4326": x longitude,
# y latitude; any EPSG code, PROJ string or WKT) or a LocalFrame.
Frame = Union[None, str, LocalFrame]


def frame_proto(frame: Frame) -> "Optional[terrain_pb2.Frame]":
    """The proto of `frame`, or None for the source CRS."""
    if frame is None:
        return None
    if isinstance(frame, str):
        return terrain_pb2.Frame(crs=frame)
    if isinstance(frame, LocalFrame):
        return terrain_pb2.Frame(local=terrain_pb2.LocalFrame(
            longitude=float(frame.longitude), latitude=float(frame.latitude),
            height=float(frame.height)))
    raise TypeError(f"a frame is None, a CRS string or a LocalFrame, not {type(frame).__name__}")


def point_proto(point: Point) -> "terrain_pb2.Point2":
    """A Point2 from an (x, y) pair (anything indexable; NaN passes through)."""
    x, y = point
    return terrain_pb2.Point2(x=float(x), y=float(y))
