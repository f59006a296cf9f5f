"""The generated gRPC/protobuf modules (built by setup.py's build step, never committed)."""

try:
    from ._proto.terrain.v1 import terrain_pb2, terrain_pb2_grpc
except ImportError as error:  # running from a source tree that was never built
    raise ImportError(
        "terrain_follow: the generated stubs (terrain_follow/_proto) are missing; install the "
        "package (pip install client/python), or for a source checkout generate them in place "
        "with an editable install (pip install -e client/python)") from error

try:  # grpcio-health-checking's stubs when installed, else ours from the same proto
    from grpc_health.v1 import health_pb2, health_pb2_grpc
except ImportError:
    from ._proto.grpc.health.v1 import health_pb2, health_pb2_grpc

__all__ = ["terrain_pb2", "terrain_pb2_grpc", "health_pb2", "health_pb2_grpc"]
