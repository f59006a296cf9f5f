"""terrain_follow against real tf-server processes (TF_SERVER: the binary; run by ctest through
tests/python/run_python_tests.sh, or by hand:
TF_SERVER=build/server/tf-server python3 -m unittest discover -s tests/python)."""

from __future__ import annotations

import math
import os
import random
import subprocess
import sys
import threading
import time
import unittest
from types import SimpleNamespace
from typing import Dict, List, Tuple

import grpc

from terrain_follow import (EntityResult, Footprint, HealthStatus, LocalFrame, LocateStatus,
                            TerrainClient, TerrainError, TriangleRef)
from terrain_follow._stubs import terrain_pb2
from terrain_follow.follower import _Request
from tfserver import SOURCE_DIR, AsciiGrid, TfServer, free_port

MAX_BATCH = 50
MAX_ENTITIES = 200

SERVER: TfServer
GRID: AsciiGrid


def setUpModule() -> None:
    global SERVER, GRID
    GRID = AsciiGrid.read()
    SERVER = TfServer(["--max-batch", str(MAX_BATCH), "--max-entities", str(MAX_ENTITIES)])
    SERVER.start()


def tearDownModule() -> None:
    SERVER.close()


def same_height(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def query_all(client: TerrainClient, points: List[Tuple[float, float]]):
    """query_heights in batches of at most MAX_BATCH points."""
    results = []
    for i in range(0, len(points), MAX_BATCH):
        results.extend(client.query_heights(points[i:i + MAX_BATCH]))
    return results


class Walk:
    """Random walkers inside the terrain's bounds; remembers every position sent per entity."""

    def __init__(self, info, entities: List[int], seed: int) -> None:
        self.rng = random.Random(seed)
        self.info = info
        self.step = 1.5 * info.mean_edge_length
        self.pos = {e: self._random_point() for e in entities}
        self.sent: Dict[int, List[Tuple[float, float]]] = {e: [] for e in entities}

    def _random_point(self) -> Tuple[float, float]:
        i = self.info
        return (self.rng.uniform(i.min_x, i.max_x), self.rng.uniform(i.min_y, i.max_y))

    def next_batch(self) -> List[Tuple[int, float, float]]:
        i = self.info
        batch = []
        for e, (x, y) in self.pos.items():
            a = self.rng.uniform(0, 2 * math.pi)
            x = min(max(x + self.step * math.cos(a), i.min_x), i.max_x)
            y = min(max(y + self.step * math.sin(a), i.min_y), i.max_y)
            self.pos[e] = (x, y)
            self.sent[e].append((x, y))
            batch.append((e, x, y))
        return batch


def check_walk_answers(case: unittest.TestCase, walk: Walk, results: List[EntityResult],
                       client: TerrainClient) -> None:
    """Every update answered exactly once, in order, with query_heights' heights."""
    by_entity: Dict[int, List[EntityResult]] = {e: [] for e in walk.sent}
    for r in results:
        by_entity[r.entity_id].append(r)
    for e, sent in walk.sent.items():
        got = by_entity[e]
        case.assertEqual([r.sequence for r in got], list(range(1, len(sent) + 1)),
                         f"entity {e}: sequences")
        expected = query_all(client, sent)
        for r, q, p in zip(got, expected, sent):
            case.assertEqual(r.status, q.status, f"entity {e} seq {r.sequence} at {p}")
            case.assertTrue(same_height(r.height, q.height),
                            f"entity {e} seq {r.sequence} at {p}: {r.height} != {q.height}")
            case.assertEqual(r.position, p)


class ClientTestCase(unittest.TestCase):
    def setUp(self) -> None:
        self.client = TerrainClient(SERVER.address, timeout=10)
        self.info = self.client.info()

    def tearDown(self) -> None:
        self.client.close()

class InfoAndHealthTest(ClientTestCase):
    def test_info_describes_the_bundled_terrain_and_the_limits(self) -> None:
        info = self.info
        self.assertEqual(info.source_name, "default_terrain.asc")
        # Ids are padded per shard (to multiples of 4096): at least every sample's vertex.
        self.assertGreaterEqual(info.vertex_count, GRID.ncols * GRID.nrows)
        self.assertEqual(info.surface_triangle_count, 2 * (GRID.ncols - 1) * (GRID.nrows - 1))
        # Read through GDAL, as any input: its CRS is known by code (issue: it was lost).
        self.assertEqual(info.epsg, 26918)
        x0, y_north = GRID.vertex(0, 0)
        x1, y_south = GRID.vertex(GRID.nrows - 1, GRID.ncols - 1)
        self.assertEqual(info.bounds, (x0, y_south, x1, y_north))
        self.assertEqual(info.max_batch_updates, MAX_BATCH)
        self.assertEqual(info.max_entities_per_stream, MAX_ENTITIES)
        self.assertEqual(info.locator, "nas")
        self.assertEqual(info.layout, "mesh")  # --terrain keeps the mesh (packs of rasters: grid)
        self.assertNotEqual(info.pack_id, 0)
        self.assertIn("UTM", info.crs_wkt)

    def test_health_is_serving(self) -> None:
        self.assertEqual(self.client.health(), HealthStatus.SERVING)
        self.assertEqual(self.client.health(""), HealthStatus.SERVING)

    def test_health_of_an_unknown_service_raises_not_found(self) -> None:
        with self.assertRaises(TerrainError) as caught:
            self.client.health("no.such.Service")
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)

    def test_an_unreachable_server_raises_unavailable(self) -> None:
        with TerrainClient(f"127.0.0.1:{free_port()}", timeout=2) as client:
            with self.assertRaises(TerrainError) as caught:
                client.info()
        self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE)
        self.assertEqual(caught.exception.method, "GetTerrainInfo")
        self.assertIn("UNAVAILABLE", str(caught.exception))


class QueryHeightsTest(ClientTestCase):
    def test_grid_vertices_return_the_grid_values_exactly(self) -> None:
        rng = random.Random(7)
        cells = [(0, 0), (0, GRID.ncols - 1), (GRID.nrows - 1, 0),
                 (GRID.nrows - 1, GRID.ncols - 1)]
        cells += [(rng.randrange(GRID.nrows), rng.randrange(GRID.ncols))
                  for _ in range(MAX_BATCH - len(cells))]
        results = self.client.query_heights([GRID.vertex(r, c) for r, c in cells])
        self.assertEqual(len(results), len(cells))
        for (r, c), result in zip(cells, results):
            self.assertEqual(result.status, LocateStatus.OK, (r, c))
            self.assertEqual(result.height, GRID.height(r, c), (r, c))
            self.assertIsInstance(result.triangle, TriangleRef)
            self.assertEqual(result.triangle.pack_id, self.info.pack_id)
            self.assertLess(result.triangle.triangle, self.info.triangle_count)
            self.assertAlmostEqual(math.hypot(*result.normal), 1.0, places=9)
            self.assertGreater(result.normal.z, 0)
            self.assertTrue(0 <= result.slope_degrees < 90)
            self.assertGreaterEqual(result.tests, 1)

    def test_a_cell_centre_lies_between_its_corner_heights(self) -> None:
        x0, y0 = GRID.vertex(10, 10)
        corners = [GRID.height(10, 10), GRID.height(10, 11), GRID.height(11, 10),
                   GRID.height(11, 11)]
        [result] = self.client.query_heights([(x0 + GRID.cellsize / 2, y0 - GRID.cellsize / 2)])
        self.assertEqual(result.status, LocateStatus.OK)
        self.assertTrue(min(corners) <= result.height <= max(corners))

    def test_outside_and_invalid_points_get_statuses(self) -> None:
        i = self.info
        points = [(i.min_x - 1000, i.min_y), (i.max_x + 0.5, i.max_y + 0.5), (math.nan, i.min_y),
                  (i.min_x, math.nan), (math.inf, i.min_y), GRID.vertex(5, 5)]
        results = self.client.query_heights(points)
        self.assertEqual([r.status for r in results],
                         [LocateStatus.OUTSIDE] * 2 + [LocateStatus.INVALID_POSITION] * 3 +
                         [LocateStatus.OK])
        for r in results[:5]:
            self.assertTrue(math.isnan(r.height))
            self.assertIsNone(r.triangle)
            self.assertIsNone(r.normal)
            self.assertFalse(r.ok)
        self.assertTrue(results[5].ok)

    def test_an_empty_batch_gets_no_results(self) -> None:
        self.assertEqual(self.client.query_heights([]), [])

    def test_a_batch_over_max_batch_is_split_and_the_raw_call_is_refused(self) -> None:
        points = [GRID.vertex(r % GRID.nrows, r % GRID.ncols) for r in range(2 * MAX_BATCH + 3)]
        results = self.client.query_heights(points)  # three calls within the server's limit
        self.assertEqual(len(results), len(points))
        for (x, y), result in zip(points, results):
            self.assertEqual(result.status, LocateStatus.OK)
        self.assertEqual([r.height for r in results[:MAX_BATCH]],
                         [r.height for r in self.client.query_heights(points[:MAX_BATCH])])
        request = terrain_pb2.QueryHeightsRequest()
        for x, y in points[:MAX_BATCH + 1]:
            request.points.add(x=x, y=y)
        with self.assertRaises(grpc.RpcError) as caught:
            self.client.stub.QueryHeights(request, timeout=10)
        self.assertEqual(caught.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("max_batch_updates", caught.exception.details())


class FrameTest(ClientTestCase):
    # A point of the bundled terrain (NAD83 / UTM 18N, Vermont) by its longitude and latitude.
    LONLAT = (-72.9, 44.1)

    def test_longitude_latitude_and_a_local_frame_name_the_same_ground(self) -> None:
        [wgs84] = self.client.query_heights([self.LONLAT], frame="EPSG:4326")
        self.assertEqual(wgs84.status, LocateStatus.OK)
        [local] = self.client.query_heights([(0.0, 0.0)], frame=LocalFrame(*self.LONLAT, 100.0))
        self.assertEqual(local.triangle, wgs84.triangle)
        self.assertAlmostEqual(local.height, wgs84.height - 100.0, places=6)

    def test_numpy_columns_in_and_out(self) -> None:
        import numpy as np
        east = np.column_stack([np.linspace(-500, 500, 2 * MAX_BATCH + 1), np.zeros(2 * MAX_BATCH + 1)])
        columns = self.client.query_heights_array(east, frame=LocalFrame(*self.LONLAT, 0.0))
        self.assertEqual(columns["height"].shape, (2 * MAX_BATCH + 1,))
        self.assertEqual(columns["normal"].shape, (2 * MAX_BATCH + 1, 3))
        self.assertTrue((columns["status"] == int(LocateStatus.OK)).all())
        one = self.client.query_heights([tuple(east[7])], frame=LocalFrame(*self.LONLAT, 0.0))
        self.assertEqual(columns["height"][7], one[0].height)
        with self.assertRaises(ValueError):
            self.client.query_heights_array(np.zeros((3, 3)))

    def test_numpy_columns_are_the_rows_answers(self) -> None:
        # Inside, outside and NaN points, in several batches: the columns' values are the rows'.
        import numpy as np
        rng = np.random.default_rng(5)
        xy = np.column_stack([rng.uniform(GRID.xll - 200, GRID.xll + GRID.ncols * GRID.cellsize + 200, 3 * MAX_BATCH + 7),
                              rng.uniform(GRID.yll - 200, GRID.yll + GRID.nrows * GRID.cellsize + 200, 3 * MAX_BATCH + 7)])
        xy[5, 0] = np.nan
        columns = self.client.query_heights_array(xy)
        rows = self.client.query_heights([tuple(p) for p in xy])
        statuses = set()
        for i, r in enumerate(rows):
            statuses.add(r.status)
            self.assertEqual(columns["status"][i], int(r.status))
            self.assertEqual(columns["tests"][i], r.tests)
            if r.triangle is None:
                self.assertEqual(columns["triangle"][i], -1)
                self.assertTrue(np.isnan(columns["slope_degrees"][i]))
            else:
                self.assertEqual(columns["triangle"][i], r.triangle.triangle)
                self.assertEqual(tuple(columns["normal"][i]), r.normal)
                self.assertAlmostEqual(columns["slope_degrees"][i], r.slope_degrees, places=9)
            if np.isnan(r.height):
                self.assertTrue(np.isnan(columns["height"][i]))
            else:
                self.assertEqual(columns["height"][i], r.height)
        self.assertIn(LocateStatus.OK, statuses)
        self.assertIn(LocateStatus.OUTSIDE, statuses)
        self.assertIn(LocateStatus.INVALID_POSITION, statuses)
        bare = self.client.query_heights_array(xy[:10], normals=False)
        self.assertNotIn("normal", bare)
        self.assertEqual(list(bare["height"][:5]), list(columns["height"][:5]))

    def test_a_bad_frame_and_an_unknown_dataset_raise(self) -> None:
        with self.assertRaises(TerrainError) as caught:
            self.client.query_heights([self.LONLAT], frame="EPSG:0")
        self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("QueryHeightsRequest.frame", caught.exception.message)
        with self.assertRaises(TerrainError) as caught:
            self.client.info("mars")
        self.assertEqual(caught.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertEqual(self.info.datasets, ("default",))
        self.assertEqual(self.info.default_dataset, "default")

    def test_a_follower_in_a_frame_is_answered_in_it(self) -> None:
        [expected] = self.client.query_heights([self.LONLAT], frame="EPSG:4326")
        with self.client.follower(frame="EPSG:4326", dataset="default") as follower:
            follower.send([(1, *self.LONLAT)])
            [result] = list(follower.results(timeout=10))
        self.assertEqual(result.height, expected.height)
        self.assertEqual(result.position, self.LONLAT)


class SamplePathTest(ClientTestCase):
    def test_a_path_along_a_grid_row_samples_the_grid_values(self) -> None:
        row, first, count = 40, 20, 30
        start, end = GRID.vertex(row, first), GRID.vertex(row, first + count)
        path = self.client.sample_path([start, end], GRID.cellsize)
        self.assertFalse(path.blocked)
        self.assertAlmostEqual(path.length, count * GRID.cellsize)
        self.assertEqual(len(path.samples), count + 1)
        for k, sample in enumerate(path.samples):
            self.assertAlmostEqual(sample.distance, k * GRID.cellsize)
            self.assertAlmostEqual(sample.position[0], GRID.vertex(row, first + k)[0], places=6)
            self.assertAlmostEqual(sample.position[1], start[1], places=6)
            self.assertEqual(sample.status, LocateStatus.OK)
            self.assertAlmostEqual(sample.height, GRID.height(row, first + k), places=6)

    def test_samples_agree_with_query_heights_and_end_at_the_last_vertex(self) -> None:
        vertices = [GRID.vertex(30, 30), GRID.vertex(60, 45), GRID.vertex(50, 100)]
        path = self.client.sample_path(vertices, 77.0)
        self.assertEqual(path.samples[0].distance, 0.0)
        self.assertAlmostEqual(path.samples[-1].distance, path.length)
        self.assertAlmostEqual(path.samples[-1].position[0], vertices[-1][0], places=6)
        heights = self.client.query_heights([s.position for s in path.samples][:MAX_BATCH])
        for sample, q in zip(path.samples, heights):
            self.assertEqual(sample.status, q.status)
            self.assertAlmostEqual(sample.height, q.height, places=6)

    def test_a_path_leaving_the_terrain_has_outside_samples_and_continues(self) -> None:
        y = GRID.vertex(20, 0)[1]
        path = self.client.sample_path([(self.info.min_x - 500, y), (self.info.min_x + 500, y)],
                                       100.0)
        statuses = [s.status for s in path.samples]
        self.assertEqual(statuses[0], LocateStatus.OUTSIDE)
        self.assertEqual(statuses[-1], LocateStatus.OK)
        self.assertTrue(math.isnan(path.samples[0].height))
        self.assertEqual(len(path.samples), 11)

    def test_bad_paths_raise_invalid_argument(self) -> None:
        for vertices, spacing in (([], 10.0), ([GRID.vertex(0, 0), GRID.vertex(1, 1)], 0.0),
                                  ([GRID.vertex(0, 0), GRID.vertex(1, 1)], -5.0)):
            with self.assertRaises(TerrainError) as caught:
                self.client.sample_path(vertices, spacing)
            self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)


class FollowerTest(ClientTestCase):
    def test_several_entities_every_update_answered_once_in_order(self) -> None:
        walk = Walk(self.info, [3, 17, 42, 1000, 2**63 + 5], seed=11)
        results: List[EntityResult] = []
        with self.client.follower() as follower:
            for step in range(40):
                sequences = follower.send(walk.next_batch())
                self.assertEqual(sequences, [step + 1] * len(walk.pos))
                if step % 7 == 0:  # read some steps right away, let others pile up
                    results.extend(follower.results(timeout=10))
            results.extend(follower.results(timeout=10))
            self.assertEqual(follower.pending_updates, 0)
            self.assertEqual(follower.last_sequence(42), 40)
            self.assertIsNotNone(follower.hint(42))
        self.assertEqual(len(results), 40 * len(walk.pos))
        check_walk_answers(self, walk, results, self.client)
        # A stream keeps sessions: walking a step or two costs a few tests, not a search.
        later = [r.tests for r in results[5 * len(walk.pos):]]
        self.assertLess(sum(later) / len(later), 8)

    def test_callback_delivery_and_repeated_entities_in_one_request(self) -> None:
        got: List[EntityResult] = []
        threads = set()

        def on_result(result: EntityResult) -> None:
            got.append(result)
            threads.add(threading.current_thread().name)

        a, b = GRID.vertex(10, 10), GRID.vertex(10, 11)
        with self.client.follower(on_result=on_result) as follower:
            self.assertEqual(follower.send([(7, *a), (7, *b), (8, *a)]), [1, 2, 1])
            self.assertEqual(follower.send([(7, *a)]), [3])
            follower.flush(timeout=10)
            self.assertEqual(list(follower.results()), [])  # the callback took them
        self.assertEqual([(r.entity_id, r.sequence) for r in got], [(7, 1), (7, 2), (8, 1), (7, 3)])
        self.assertEqual([r.height for r in got],
                         [GRID.height(10, 10), GRID.height(10, 11), GRID.height(10, 10),
                          GRID.height(10, 10)])
        self.assertEqual(threads, {"terrain-follower"})

    def test_outside_and_nan_updates_are_statuses_and_the_stream_goes_on(self) -> None:
        with self.client.follower() as follower:
            follower.send([(1, self.info.min_x - 100, self.info.min_y), (2, math.nan, 0.0),
                           (3, *GRID.vertex(3, 3))])
            statuses = [r.status for r in follower.results(timeout=10)]
            self.assertEqual(statuses, [LocateStatus.OUTSIDE, LocateStatus.INVALID_POSITION,
                                        LocateStatus.OK])
            follower.send([(1, *GRID.vertex(4, 4))])
            [r] = list(follower.results(timeout=10))
            self.assertEqual((r.sequence, r.status, r.height),
                             (2, LocateStatus.OK, GRID.height(4, 4)))

    def test_release_frees_sessions_so_the_entity_limit_allows_new_ones(self) -> None:
        with self.client.follower() as follower:
            for base in range(0, 3 * MAX_ENTITIES, MAX_BATCH):  # 3x the limit, released in turn
                ids = range(base, base + MAX_BATCH)
                follower.send([(e, *GRID.vertex(e % GRID.nrows, 5)) for e in ids])
                follower.release(ids)
            results = list(follower.results(timeout=10))
        self.assertEqual(len(results), 3 * MAX_ENTITIES)
        self.assertTrue(all(r.ok for r in results))

    def test_too_many_entities_raise_resource_exhausted(self) -> None:
        follower = self.client.follower()
        try:
            for base in range(0, MAX_ENTITIES + MAX_BATCH, MAX_BATCH):
                follower.send([(e, *GRID.vertex(7, 7)) for e in range(base, base + MAX_BATCH)])
            with self.assertRaises(TerrainError) as caught:
                follower.flush(timeout=10)
            self.assertEqual(caught.exception.code, grpc.StatusCode.RESOURCE_EXHAUSTED)
            self.assertIn("max_entities_per_stream", caught.exception.message)
            with self.assertRaises(TerrainError):  # the follower stays failed
                follower.send([(1, *GRID.vertex(7, 7))])
        finally:
            follower.close()

    def test_a_batch_over_max_batch_raises_invalid_argument(self) -> None:
        follower = self.client.follower()
        try:
            follower.send([(1, *GRID.vertex(1, 1))])
            follower.send([(e, *GRID.vertex(2, 2)) for e in range(MAX_BATCH + 1)])
            with self.assertRaises(TerrainError) as caught:
                list(follower.results(timeout=10))
            self.assertEqual(caught.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
            self.assertEqual(caught.exception.method, "Follow")
            self.assertIn("max_batch_updates", str(caught.exception))
            self.assertEqual(follower.last_sequence(1), 1)  # the one before it was delivered
        finally:
            follower.close()

    def test_a_server_that_never_comes_back_raises_unavailable(self) -> None:
        with TerrainClient(f"127.0.0.1:{free_port()}") as client:
            follower = client.follower(reconnect_timeout=1.0)
            try:
                follower.send([(1, 0.0, 0.0)])
                start = time.monotonic()
                with self.assertRaises(TerrainError) as caught:
                    follower.flush(timeout=20)
                self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE)
                self.assertLess(time.monotonic() - start, 10)
            finally:
                follower.close(timeout=1)

    def test_results_not_above_the_last_delivered_sequence_are_dropped(self) -> None:
        # White box: answers the follower's pending request with a hand-made response.
        with TerrainClient(f"127.0.0.1:{free_port()}") as client:
            follower = client.follower()
            follower._cancelled = True  # keep its thread from opening a stream
            with follower._cond:
                follower._cond.notify_all()
            follower._thread.join(5)
            follower._last_sent[5] = 3
            follower._pending.append(_Request([(5, 2, 0, 0), (5, 3, 0, 0)], []))
            follower._last_delivered[5] = 2
            response = terrain_pb2.FollowResponse()
            for seq in (2, 3):
                response.results.add(entity_id=5, sequence=seq, status=1, height=float(seq))
            follower._deliver(response)
            self.assertEqual([(r.sequence, r.height) for r in follower.results()], [(3, 3.0)])
            self.assertEqual(follower.duplicates_dropped, 1)
            self.assertEqual(follower.last_sequence(5), 3)

    def test_an_entitys_first_update_on_a_stream_carries_its_last_triangle(self) -> None:
        # White box: the wire form of requests on a fresh stream (as after a reconnect).
        from terrain_follow.follower import _Stream
        with TerrainClient(f"127.0.0.1:{free_port()}") as client:
            follower = client.follower()
            follower._hints[1] = TriangleRef(99, 7)
            stream = _Stream()
            first = follower._message(
                _Request([(1, 4, 0, 0, 0, False), (1, 5, 0, 0, 0, False), (2, 1, 0, 0, 0, False)],
                         []), stream)
            self.assertEqual([u.HasField("hint") for u in first.updates], [True, False, False])
            self.assertEqual((first.updates[0].hint.pack_id, first.updates[0].hint.triangle),
                             (99, 7))
            later = follower._message(_Request([(1, 6, 0, 0, 0, False)], [1]), stream)
            self.assertFalse(later.updates[0].HasField("hint"))
            self.assertEqual(list(later.released_entity_ids), [1])
            again = follower._message(_Request([(1, 7, 0, 0, 0, False)], []), stream)  # anew
            self.assertTrue(again.updates[0].HasField("hint"))
            follower.close(timeout=1)


class FollowerRestartTest(unittest.TestCase):
    def test_the_follower_resumes_across_a_server_restart(self) -> None:
        first = TfServer().start()
        second = TfServer(port=first.port)
        try:
            with TerrainClient(first.address) as client:
                info = client.info()
                walk = Walk(info, list(range(1, 9)), seed=5)
                results: List[EntityResult] = []
                follower = client.follower(on_result=results.append, reconnect_timeout=20)
                for _ in range(15):
                    follower.send(walk.next_batch())
                follower.flush(timeout=10)
                hints = {e: follower.hint(e) for e in walk.pos}
                self.assertTrue(all(h is not None for h in hints.values()))
                # Requests the server has received but never answers, then it dies.
                first.pause()
                for _ in range(3):
                    follower.send(walk.next_batch())
                time.sleep(0.2)
                self.assertEqual(follower.pending_updates, 3 * len(walk.pos))
                first.kill()
                for _ in range(5):  # sent while no server runs
                    follower.send(walk.next_batch())
                time.sleep(0.3)
                second.start()
                for _ in range(15):
                    follower.send(walk.next_batch())
                follower.flush(timeout=30)
                self.assertGreaterEqual(follower.reconnects, 1)
                self.assertEqual(follower.duplicates_dropped, 0)
                follower.close()
                self.assertEqual(len(results), 38 * len(walk.pos))
                # The new server serves the same terrain: the same pack id, so hints apply.
                self.assertEqual(client.info().pack_id, info.pack_id)
                check_walk_answers(self, walk, results, client)
        finally:
            first.close()
            second.close()


class VersionFloorTest(unittest.TestCase):
    """A client never takes an answer from older ground than it was answered from before: a
    server behind that version (a replica still catching up with the edit feed) is refused
    with UNAVAILABLE, and a follower's updates wait, resent, until the server has the edit."""

    @staticmethod
    def edit(client: TerrainClient, at: Tuple[float, float]) -> int:
        request = terrain_pb2.EditTerrainRequest(
            operation=terrain_pb2.EditTerrainRequest.RAISE, radius=500, falloff=500, amount=20,
            edit_id="raise-1", centre=terrain_pb2.Point2(x=at[0], y=at[1]))
        return client._call("EditTerrain", client._admin.EditTerrain, request).terrain_version

    def test_older_ground_is_refused_and_a_follower_waits_for_the_edit(self) -> None:
        import tempfile
        with tempfile.TemporaryDirectory() as first_log, \
                tempfile.TemporaryDirectory() as second_log:
            first = TfServer(["--edits-dir", first_log]).start()
            second = TfServer(["--edits-dir", second_log], port=first.port)
            try:
                with TerrainClient(first.address) as client:
                    info = client.info()
                    middle = ((info.min_x + info.max_x) / 2, (info.min_y + info.max_y) / 2)
                    results: List[EntityResult] = []
                    follower = client.follower(on_result=results.append, reconnect_timeout=30)
                    follower.send([(1, *middle)])
                    follower.flush(timeout=10)
                    self.assertEqual(follower.terrain_version, 0)
                    self.assertEqual(self.edit(client, middle), 1)
                    raised = client.query_heights([middle])[0].height
                    self.assertEqual(client.terrain_versions[""], 1)
                    follower.send([(1, *middle)])
                    follower.flush(timeout=10)
                    self.assertEqual(follower.terrain_version, 1)
                    # The server is replaced by one at version 0: behind what the client saw.
                    first.kill()
                    second.start()
                    with self.assertRaises(TerrainError) as caught:
                        client.query_heights([middle])
                    self.assertEqual(caught.exception.code, grpc.StatusCode.UNAVAILABLE)
                    self.assertIn("older than the version 1", caught.exception.message)
                    follower.send([(1, *middle)])
                    time.sleep(1.0)
                    self.assertEqual(len(results), 2, "answered from older ground")
                    # The same edit reaches it (as the feed would bring it): answered now.
                    self.assertEqual(self.edit(client, middle), 1)
                    follower.flush(timeout=20)
                    self.assertEqual(len(results), 3)
                    self.assertEqual(results[-1].height, raised)
                    self.assertGreaterEqual(follower.reconnects, 1)
                    follower.close()
            finally:
                first.close()
                second.close()


class BodyFollowerTest(unittest.TestCase):
    def test_a_body_is_declared_again_on_the_new_server_after_a_restart(self) -> None:
        first = TfServer().start()
        second = TfServer(port=first.port)
        try:
            with TerrainClient(first.address) as client:
                info = client.info()
                size = min(info.max_x - info.min_x, info.max_y - info.min_y)
                half_length = min(size / 40, 0.8 * info.max_body_extent)
                half_width = half_length / 2
                car = Footprint(contacts=((half_length, half_width), (half_length, -half_width),
                                          (-half_length, half_width), (-half_length, -half_width)))
                rng = random.Random(3)
                results: List[EntityResult] = []
                follower = client.follower(on_result=results.append, reconnect_timeout=20)
                follower.declare_body(7, car)
                sent = []

                def drive(steps: int) -> None:
                    for _ in range(steps):
                        x = rng.uniform(info.min_x + size / 10, info.max_x - size / 10)
                        y = rng.uniform(info.min_y + size / 10, info.max_y - size / 10)
                        heading = rng.uniform(-math.pi, math.pi)
                        follower.send([(7, x, y, heading)])
                        sent.append((x, y, heading))

                drive(5)
                follower.flush(timeout=10)
                first.kill()
                second.start()
                drive(5)
                follower.flush(timeout=30)
                self.assertGreaterEqual(follower.reconnects, 1)
                follower.close()
                self.assertEqual(len(results), len(sent))
                for result, (x, y, heading) in zip(results, sent):
                    self.assertIsNotNone(result.body, f"update {result.sequence}")
                    assert result.body is not None
                    self.assertEqual(len(result.body.contacts), 4)
                    c, s = math.cos(heading), math.sin(heading)
                    wheels = [(x + cx * c - cy * s, y + cx * s + cy * c) for cx, cy in car.contacts]
                    truth = client.query_heights(wheels)
                    for contact, want in zip(result.body.contacts, truth):
                        self.assertEqual(contact.status, LocateStatus.OK)
                        self.assertEqual(contact.height, want.height)
                    self.assertEqual(result.status, LocateStatus.OK)
                    self.assertIsNotNone(result.body.pose)
                    assert result.body.pose is not None
                    self.assertEqual(result.height, result.body.pose.height)
                    self.assertGreater(result.body.session_units, 1)
        finally:
            first.close()
            second.close()

    def test_a_footprint_that_cannot_be_followed_raises_invalid_argument(self) -> None:
        with TerrainClient(SERVER.address) as client:
            info = client.info()
            self.assertEqual(info.max_body_contacts, 16)
            follower = client.follower()
            follower.declare_body(1, Footprint(contacts=((1.0, 0.0), (-1.0, 0.0))))
            follower.send([(1, info.min_x, info.min_y)])
            with self.assertRaises(TerrainError) as raised:
                follower.flush(timeout=10)
            self.assertEqual(raised.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
            self.assertIn("two contacts", str(raised.exception))
            follower.close(timeout=1)


class ColumnFollowerTest(unittest.TestCase):
    """send_array: packed columns in and numpy columns out, with the rows' guarantees."""

    @staticmethod
    def rows_of(answer) -> List[SimpleNamespace]:
        return [SimpleNamespace(entity_id=int(answer.entity_id[i]),
                                sequence=int(answer.sequence[i]), status=int(answer.status[i]),
                                height=float(answer.height[i]),
                                position=(float(answer.position[i, 0]),
                                          float(answer.position[i, 1])))
                for i in range(len(answer.entity_id))]

    def test_columns_resume_across_a_server_restart_with_their_hints(self) -> None:
        import numpy as np
        first = TfServer().start()
        second = TfServer(port=first.port)
        try:
            with TerrainClient(first.address) as client:
                info = client.info()
                walk = Walk(info, list(range(1, 9)), seed=6)
                answers = []
                follower = client.follower(on_columns=answers.append, reconnect_timeout=20)

                def send() -> None:
                    batch = walk.next_batch()
                    follower.send_array([e for e, _, _ in batch],
                                        np.array([(x, y) for _, x, y in batch]), normals=True)

                for _ in range(10):
                    send()
                follower.flush(timeout=10)
                self.assertTrue(all(follower.hint(e) is not None for e in walk.pos))
                first.pause()
                for _ in range(3):
                    send()
                time.sleep(0.2)
                self.assertEqual(follower.pending_updates, 3 * len(walk.pos))
                first.kill()
                second.start()
                for _ in range(10):
                    send()
                follower.flush(timeout=30)
                self.assertGreaterEqual(follower.reconnects, 1)
                follower.close()
                self.assertEqual(len(answers), 23)
                self.assertEqual(answers[0].normal.shape, (len(walk.pos), 3))
                check_walk_answers(self, walk, [r for a in answers for r in self.rows_of(a)],
                                   client)
        finally:
            first.close()
            second.close()

    def test_column_results_queue_and_shape_errors(self) -> None:
        import numpy as np
        with TerrainClient(SERVER.address) as client:
            follower = client.follower()
            sequences = follower.send_array([7, 8, 7], np.array([[1.0, 2.0], [3.0, 4.0],
                                                                 [5.0, 6.0]]))
            self.assertEqual(sequences.tolist(), [1, 1, 2])
            [answer] = list(follower.column_results(timeout=10))
            self.assertEqual(answer.sequence.tolist(), [1, 1, 2])
            self.assertIsNone(answer.normal)
            with self.assertRaises(ValueError):
                follower.send_array([1, 2], np.zeros((3, 2)))
            # White box: an entity's first row on a stream carries its last triangle.
            from terrain_follow.follower import NO_TRIANGLE, _Columns, _Stream
            follower._hints[7] = TriangleRef(99, 5, 4)
            follower._hints[9] = TriangleRef(99, 6, 2)
            rows = _Columns(np.array([7, 9, 7], dtype=np.uint64), np.array([3, 1, 4]),
                            np.zeros(3), np.zeros(3), False)
            stream = _Stream()
            message = follower._message(_Request([], [], rows), stream)
            self.assertEqual(list(message.columns.hint_triangle), [5, 6, NO_TRIANGLE])
            self.assertEqual(message.columns.hint_pack_id, 99)
            # One salt for the message: the oldest of its hints' versions.
            self.assertEqual(message.columns.hint_terrain_version, 2)
            again = follower._message(_Request([], [], rows), stream)
            self.assertEqual(len(again.columns.hint_triangle), 0)
            follower.close()


class ExampleTest(unittest.TestCase):
    def test_follow_walk_prints_heights(self) -> None:
        script = SOURCE_DIR / "client" / "python" / "examples" / "follow_walk.py"
        done = subprocess.run([sys.executable, str(script), "--server", SERVER.address,
                               "--entities", "3", "--steps", "4"],
                              capture_output=True, text=True, timeout=60,
                              env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
        self.assertEqual(done.returncode, 0, done.stderr)
        lines = done.stdout.splitlines()
        self.assertIn("default_terrain.asc", lines[0])
        self.assertEqual(len(lines), 5, done.stdout)
        self.assertEqual(lines[-1].count("#"), 3)

    def test_follow_walk_reports_an_unreachable_server(self) -> None:
        script = SOURCE_DIR / "client" / "python" / "examples" / "follow_walk.py"
        done = subprocess.run([sys.executable, str(script), "--server",
                               f"127.0.0.1:{free_port()}"], capture_output=True, text=True,
                              timeout=60)
        self.assertEqual(done.returncode, 1)
        self.assertIn("UNAVAILABLE", done.stderr)


if __name__ == "__main__":
    unittest.main()
