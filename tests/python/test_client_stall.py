"""terrain_follow's follower against a Follow service that never answers (a replica cut off
behind a proxy that keeps the connection open): the stream is cancelled after answer_timeout and
the updates are resent on a new one, without the follower failing."""

from __future__ import annotations

import threading
import time
import unittest
from concurrent import futures

import grpc

from terrain_follow import TerrainClient
from terrain_follow._stubs import terrain_pb2_grpc


class SilentFollow(terrain_pb2_grpc.TerrainServiceServicer):
    def __init__(self) -> None:
        self.streams = 0
        self.lock = threading.Lock()

    def Follow(self, request_iterator, context):  # noqa: N802 (gRPC's name)
        with self.lock:
            self.streams += 1
        for _ in request_iterator:  # read everything, answer nothing
            pass
        return iter(())


class StallTest(unittest.TestCase):
    def test_a_silent_stream_is_cancelled_and_its_updates_resent(self) -> None:
        service = SilentFollow()
        server = grpc.server(futures.ThreadPoolExecutor(max_workers=8))
        terrain_pb2_grpc.add_TerrainServiceServicer_to_server(service, server)
        port = server.add_insecure_port("127.0.0.1:0")
        server.start()
        try:
            with TerrainClient(f"127.0.0.1:{port}") as client:
                follower = client.follower(answer_timeout=0.2, initial_backoff=0.02)
                follower.send([(1, 10.0, 20.0), (2, 11.0, 21.0)])
                time.sleep(1.5)
                self.assertGreaterEqual(follower.stalls, 2)
                self.assertGreaterEqual(follower.reconnects, 2)
                self.assertGreaterEqual(service.streams, 3)
                self.assertIsNone(follower.error)  # transient: the follower goes on
                self.assertEqual(follower.pending_updates, 2)  # nothing lost, nothing answered
                follower.close(timeout=0.5)
        finally:
            server.stop(0)


if __name__ == "__main__":
    unittest.main()
