"""tf-server against hostile peers, as processes on loopback sockets: descriptors run out, peers
that send only a preface or stop reading, slow metrics clients, a busy port, signals, and memory
given back after streams close. Run by ctest (server.hardening) through run_python_tests.sh;
TF_SERVER and TF_LOAD name the binaries."""

from __future__ import annotations

import os
import resource
import select
import signal
import socket
import struct
import subprocess
import tempfile
import time
import unittest
import urllib.request
from pathlib import Path
from typing import List, Optional

import h2.config
import h2.connection
import h2.errors
import h2.events

from terrain_follow import TerrainClient, TerrainError
from terrain_follow._stubs import terrain_pb2
from tfserver import SOURCE_DIR, TfServer, free_port, server_binary

PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"
# Under ASan (scripts/sanitize sets it) freed memory sits in a quarantine: resident memory says
# nothing about what the server gives back.
SANITIZED = bool(os.environ.get("TERRAIN_SANITIZED"))
SHARED_DEM = SOURCE_DIR.parent / "shared" / "data" / "terrain" / "dem" / "N44W072.hgt"


def connect(port: int) -> socket.socket:
    return socket.create_connection(("127.0.0.1", port), timeout=5)


def closed_by_peer(sock: socket.socket, within: float) -> bool:
    """Whether the peer closes `sock` within `within` seconds (whatever it sends first)."""
    deadline = time.monotonic() + within
    sock.setblocking(False)
    while time.monotonic() < deadline:
        ready, _, _ = select.select([sock], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            continue
        try:
            if not sock.recv(65536):
                return True
        except ConnectionResetError:
            return True
        except BlockingIOError:
            pass
    return False


def log_has(server: TfServer, text: str, within: float = 5.0) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if text in server.log():
            return True
        time.sleep(0.05)
    return False


def metric(port: int, series: str) -> float:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5) as response:
        for line in response.read().decode().splitlines():
            if line.startswith(series + " "):
                return float(line.split()[-1])
    raise AssertionError(f"no series {series}")


class RawGrpc:
    """A gRPC client on a raw HTTP/2 connection (h2) that sends requests and never reads an
    answer: it never grants flow-control window, the server's writes stall, and what the server
    holds for it is what this test measures."""

    def __init__(self, port: int) -> None:
        self.sock = connect(port)
        self.conn = h2.connection.H2Connection(
            config=h2.config.H2Configuration(client_side=True, header_encoding="utf-8"))
        self.conn.initiate_connection()
        self.sock.sendall(self.conn.data_to_send())
        self.authority = f"127.0.0.1:{port}"

    def call(self, method: str, message: bytes, end_stream: bool = True) -> None:
        stream = self.conn.get_next_available_stream_id()
        self.conn.send_headers(stream, [
            (":method", "POST"), (":scheme", "http"), (":path", method),
            (":authority", self.authority), ("content-type", "application/grpc"), ("te", "trailers"),
        ])
        self.conn.send_data(stream, struct.pack(">BI", 0, len(message)) + message,
                            end_stream=end_stream)
        self.sock.sendall(self.conn.data_to_send())

    def close(self) -> None:
        self.sock.close()


class DescriptorTest(unittest.TestCase):
    def test_accept_recovers_after_the_descriptors_run_out(self) -> None:
        # A descriptor limit of 300 (soft and hard): the server keeps connections below 225.
        def limit() -> None:
            resource.setrlimit(resource.RLIMIT_NOFILE, (300, 300))

        server = TfServer(preexec_fn=limit).start()
        try:
            sockets: List[socket.socket] = []
            for _ in range(600):  # far more than the limit, each sending only the preface
                try:
                    s = connect(server.port)
                    s.sendall(PREFACE)
                    sockets.append(s)
                except OSError:
                    pass
            time.sleep(0.5)
            for s in sockets:
                s.close()
            # Accept still works: a real call is answered.
            with TerrainClient(server.address, timeout=5.0) as client:
                deadline = time.monotonic() + 10
                while True:
                    try:
                        self.assertGreater(client.info().triangle_count, 0)
                        break
                    except TerrainError:
                        if time.monotonic() > deadline:
                            raise
                        time.sleep(0.2)
            server.process.send_signal(signal.SIGUSR1)
            self.assertTrue(log_has(server, "connections_refused_at_accept="), server.log())
            line = [l for l in server.log().splitlines() if "connections_refused_at_accept=" in l][-1]
            refused = int(line.split("connections_refused_at_accept=")[1].split()[0])
            self.assertGreater(refused, 0, line)
        finally:
            server.close()


class ConnectionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        cls.server = TfServer(["--handshake-timeout-seconds", "1",
                               "--max-connection-idle-seconds", "2"]).start()

    @classmethod
    def tearDownClass(cls) -> None:
        cls.server.close()

    def test_a_connection_that_sends_nothing_is_closed_after_the_handshake_timeout(self) -> None:
        with connect(self.server.port) as s:
            self.assertTrue(closed_by_peer(s, 4.0))

    def test_a_connection_that_sends_only_the_preface_is_closed(self) -> None:
        with connect(self.server.port) as s:
            s.sendall(PREFACE)
            self.assertTrue(closed_by_peer(s, 4.0))

    def test_an_idle_http2_connection_is_closed(self) -> None:
        raw = RawGrpc(self.server.port)  # a whole HTTP/2 handshake, then no call
        try:
            self.assertTrue(closed_by_peer(raw.sock, 6.0))
        finally:
            raw.close()

    def test_a_second_server_on_a_busy_port_fails_at_start(self) -> None:
        result = subprocess.run(
            [server_binary(), "--listen", self.server.address, "--metrics-listen", "off"],
            capture_output=True, text=True, timeout=30)
        self.assertEqual(result.returncode, 1, result.stdout + result.stderr)
        self.assertIn(f"cannot listen on {self.server.address}", result.stdout + result.stderr)


class KeepaliveTest(unittest.TestCase):
    def test_a_client_that_pings_too_often_is_disconnected(self) -> None:
        with TfServer(["--min-client-ping-seconds", "10"]) as server:
            raw = RawGrpc(server.port)
            try:
                codes: list[int] = []

                def read_events(timeout: float) -> bool:
                    """Reads what the server sent; False once it has closed the connection."""
                    raw.sock.settimeout(timeout)
                    try:
                        data = raw.sock.recv(65536)
                    except socket.timeout:
                        return True
                    except ConnectionResetError:
                        return False
                    if not data:
                        return False
                    for event in raw.conn.receive_data(data):
                        if isinstance(event, h2.events.ConnectionTerminated):
                            codes.append(event.error_code)
                    return True

                # Without data, one ping in ten seconds is allowed; the server may close the
                # connection right after its GOAWAY, so each ping is followed by a read.
                for i in range(6):
                    if codes:
                        break
                    try:
                        raw.conn.ping(struct.pack(">Q", i))
                        raw.sock.sendall(raw.conn.data_to_send())
                    except (BrokenPipeError, ConnectionResetError):
                        break
                    if not read_events(0.05):
                        break
                deadline = time.monotonic() + 5
                while not codes and time.monotonic() < deadline and read_events(0.5):
                    pass
                self.assertTrue(codes, "no GOAWAY for too many pings")
                self.assertEqual(codes[0], h2.errors.ErrorCodes.ENHANCE_YOUR_CALM)
            finally:
                raw.close()

    def test_connections_are_closed_at_their_maximum_age(self) -> None:
        with TfServer(["--max-connection-age-seconds", "1",
                       "--max-connection-age-grace-seconds", "1"]) as server:
            raw = RawGrpc(server.port)  # a stream open all along: age, not idleness, ends it
            update = terrain_pb2.FollowRequest()
            update.updates.add(entity_id=1, sequence=1, x=670000.0, y=4885000.0)
            raw.call("/terrain.v1.TerrainService/Follow", update.SerializeToString(),
                     end_stream=False)
            try:
                self.assertTrue(closed_by_peer(raw.sock, 8.0))
            finally:
                raw.close()


class UnaryLimitTest(unittest.TestCase):
    def test_calls_beyond_a_clients_limit_are_refused_while_its_answers_wait(self) -> None:
        metrics_port = free_port()
        with TfServer(["--metrics-listen", f"127.0.0.1:{metrics_port}",
                       "--max-client-unary-calls", "3"]) as server:
            with TerrainClient(server.address) as client:
                info = client.info()
            path = terrain_pb2.SamplePathRequest(spacing=(info.max_x - info.min_x) / 90_000)
            path.vertices.add(x=info.min_x, y=info.min_y)
            path.vertices.add(x=info.max_x, y=info.min_y)
            raw = RawGrpc(server.port)  # never reads: each call keeps its slot
            try:
                for _ in range(8):
                    raw.call("/terrain.v1.TerrainService/SamplePath", path.SerializeToString())
                deadline = time.monotonic() + 5
                series = 'terrain_limit_refusals_total{limit="max_client_unary_calls"}'
                while metric(metrics_port, series) < 5:
                    self.assertLess(time.monotonic(), deadline, "calls over the limit were taken")
                    time.sleep(0.1)
            finally:
                raw.close()


class MetricsEndpointTest(unittest.TestCase):
    def test_clients_that_trickle_bytes_do_not_block_scrapes(self) -> None:
        metrics_port = free_port()
        server = TfServer(["--metrics-listen", f"127.0.0.1:{metrics_port}"]).start()
        try:
            slow = [connect(metrics_port) for _ in range(3)]
            started = time.monotonic()
            for i in range(6):  # a byte every half second from each
                for s in slow:
                    s.sendall(b"GET /metrics HTTP/1.1\r\n"[i:i + 1])
                t0 = time.monotonic()
                self.assertGreaterEqual(metric(metrics_port, "terrain_streams"), 0)
                self.assertLess(time.monotonic() - t0, 1.5)
                time.sleep(0.5)
            # The request timeout drops them.
            for s in slow:
                self.assertTrue(closed_by_peer(s, 5.0 - (time.monotonic() - started) + 2))
        finally:
            server.close()


class SignalTest(unittest.TestCase):
    def test_sighup_and_sigusr_do_not_kill_and_sigquit_stops_at_once(self) -> None:
        server = TfServer().start()
        try:
            for sig in (signal.SIGHUP, signal.SIGUSR1, signal.SIGUSR2):
                server.process.send_signal(sig)
            # SIGHUP reloads the datasets (the bundled terrain here: prepared again, replaced).
            self.assertTrue(log_has(server, "SIGHUP received: reloading the datasets"))
            self.assertTrue(log_has(server, "reloaded in "))
            self.assertTrue(log_has(server, "SIGUSR1: streams="))
            with TerrainClient(server.address, timeout=5.0) as client:
                self.assertGreater(client.info().triangle_count, 0)
            # An open Follow stream that never ends: SIGTERM would wait for it, SIGQUIT does not.
            raw = RawGrpc(server.port)
            update = terrain_pb2.FollowRequest()
            update.updates.add(entity_id=1, sequence=1, x=670000.0, y=4885000.0)
            raw.call("/terrain.v1.TerrainService/Follow", update.SerializeToString(),
                     end_stream=False)
            self.assertTrue(log_has(server, "follow stream opened"))
            started = time.monotonic()
            server.process.send_signal(signal.SIGQUIT)
            self.assertEqual(server.process.wait(5), 0, server.log())
            self.assertLess(time.monotonic() - started, 3.0)
            self.assertIn("stopping at once", server.log())
            raw.close()
        finally:
            server.close()

    @unittest.skipUnless(SHARED_DEM.exists(), f"{SHARED_DEM} is not there")
    def test_sigterm_while_loading_exits_promptly(self) -> None:
        log = tempfile.TemporaryFile()
        process = subprocess.Popen([server_binary(), "--listen", f"127.0.0.1:{free_port()}",
                                    "--metrics-listen", "off", "--terrain", str(SHARED_DEM)],
                                   stdout=log, stderr=subprocess.STDOUT)
        try:
            time.sleep(0.5)  # loading and triangulating 1201 x 1201 samples takes seconds
            self.assertIsNone(process.poll())
            started = time.monotonic()
            process.terminate()
            self.assertEqual(process.wait(5), 1)
            self.assertLess(time.monotonic() - started, 3.0)
            log.seek(0)
            self.assertIn(b"received while loading the terrain: exiting", log.read())
        finally:
            if process.poll() is None:
                process.kill()
            log.close()


class UnreadAnswersTest(unittest.TestCase):
    @unittest.skipIf(SANITIZED, "resident memory is not the server's under ASan")
    def test_clients_that_never_read_hold_a_bounded_amount_of_memory(self) -> None:
        metrics_port = free_port()
        server = TfServer(["--metrics-listen", f"127.0.0.1:{metrics_port}",
                           "--write-timeout-seconds", "3"]).start()
        try:
            with TerrainClient(server.address) as client:
                info = client.info()
            base = server.rss_bytes()
            # 100 SamplePath calls of 100,000 samples (about 6 MB answered each), over four
            # connections that never read: 2.25 GB held before the limits.
            path = terrain_pb2.SamplePathRequest(spacing=(info.max_x - info.min_x) / 90_000)
            path.vertices.add(x=info.min_x, y=info.min_y)
            path.vertices.add(x=info.max_x, y=info.min_y)
            request = path.SerializeToString()
            raws = [RawGrpc(server.port) for _ in range(4)]
            for i in range(100):
                raws[i % 4].call("/terrain.v1.TerrainService/SamplePath", request)
            peak = 0
            deadline = time.monotonic() + 3
            while time.monotonic() < deadline:
                peak = max(peak, server.rss_bytes())
                time.sleep(0.1)
            pending = metric(metrics_port, "terrain_pending_answer_bytes")
            self.assertLessEqual(pending, 64 << 20)  # max_client_pending_bytes
            self.assertGreater(pending, 0)
            self.assertLess(peak - base, 400 << 20, f"peak {peak >> 20} MiB, base {base >> 20}")
            # The write timeout cancels them and the memory goes back.
            deadline = time.monotonic() + 10
            while metric(metrics_port, "terrain_pending_answer_bytes") > 0:
                self.assertLess(time.monotonic(), deadline, "answers still held")
                time.sleep(0.2)
            refused = metric(metrics_port,
                             'terrain_limit_refusals_total{limit="max_client_pending_bytes"}')
            self.assertGreater(refused, 0)
            time.sleep(1.5)  # the housekeeper's next round trims
            self.assertLess(server.rss_bytes() - base, 120 << 20)
            for raw in raws:
                raw.close()
        finally:
            server.close()


class MemoryReturnTest(unittest.TestCase):
    @unittest.skipUnless(os.environ.get("TF_LOAD"), "set TF_LOAD to the tf-load binary")
    @unittest.skipIf(SANITIZED, "resident memory is not the server's under ASan")
    def test_memory_of_closed_streams_goes_back_to_the_system(self) -> None:
        server = TfServer().start()
        try:
            base = server.rss_bytes()
            load = subprocess.Popen(
                [os.environ["TF_LOAD"], "--server", server.address, "--entities", "300000",
                 "--streams", "30", "--rate", "0.5", "--batch", "1000", "--duration", "3",
                 "--warmup", "0", "--check-every", "0"], stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT, text=True)
            # The peak is sampled while the streams are open: once they close, the
            # housekeeper may give the memory back before the load has even exited.
            peak = base
            while load.poll() is None:
                peak = max(peak, server.rss_bytes())
                time.sleep(0.05)
            output = load.communicate(timeout=120)[0]
            self.assertEqual(load.returncode, 0, output)
            grown = peak - base
            self.assertGreater(grown, 20 << 20)  # 300,000 sessions were held
            deadline = time.monotonic() + 10
            while server.rss_bytes() - base > grown // 4:
                self.assertLess(time.monotonic(), deadline,
                                f"RSS {server.rss_bytes() >> 20} MiB, base {base >> 20}, "
                                f"after the load {(base + grown) >> 20}")
                time.sleep(0.2)
        finally:
            server.close()


if __name__ == "__main__":
    unittest.main()
