"""terrain_follow: Python client of the terrain-follow gRPC service (terrain.v1.TerrainService).

    from terrain_follow import TerrainClient

    with TerrainClient("127.0.0.1:50051") as client:
        info = client.info()                       # bounds, CRS, limits
        heights = client.query_heights([(x, y)])   # one HeightResult per point
        # Longitude/latitude, fallback across datasets, numpy columns in and out:
        columns = client.query_heights_array(lonlat, frame="EPSG:4326", datasets=["a", "b"])
        profile = client.sample_path([(x0, y0), (x1, y1)], spacing=30.0)
    # TLS, a client certificate (mTLS) and a token: TerrainClient("host:443",
    #     credentials=tls_credentials("ca.crt", "client.crt", "client.key"), token=TOKEN)
        with client.follower() as follower:        # the Follow stream, resumed on reconnects
            follower.send([(1, x, y), (2, x2, y2)])
            for result in follower.results():
                print(result.entity_id, result.sequence, result.height)

Every failed call raises TerrainError (gRPC status code and message).
"""

from .client import DEFAULT_CHANNEL_OPTIONS, DEFAULT_TARGET, SERVICE_NAME, TerrainClient
from .errors import TerrainError
from .follower import DEFAULT_RETRY_CODES, ColumnResults, Follower, Update
from .model import (BodyPose, BodyResult, ContactGround, DiskGround, EntityResult, Footprint,
                    Frame, HealthStatus, HeightResult, LocalFrame, LocateStatus, PathSample,
                    Point, SampledPath, TerrainInfo, TriangleRef, Vector3)
from .retry import advise_retry, retry_pushback
from .security import tls_credentials

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_CHANNEL_OPTIONS", "DEFAULT_RETRY_CODES", "DEFAULT_TARGET", "SERVICE_NAME",
    "BodyPose", "BodyResult", "ColumnResults", "ContactGround", "DiskGround", "EntityResult",
    "Footprint", "Follower", "Frame", "HealthStatus", "HeightResult", "LocalFrame",
    "LocateStatus", "PathSample",
    "Point", "SampledPath", "TerrainClient", "TerrainError", "TerrainInfo", "TriangleRef",
    "Update", "Vector3", "advise_retry", "retry_pushback", "tls_credentials",
]
