"""Test helpers: a real tf-server process on a loopback port, and the bundled ESRI ASCII grid."""

from __future__ import annotations

import math
import os
import signal
import socket
import struct
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, List, Optional, Sequence, Tuple

from terrain_follow import TerrainClient, TerrainError

HERE = Path(__file__).resolve().parent
SOURCE_DIR = Path(os.environ.get("TERRAIN_SOURCE_DIR", HERE.parent.parent))
DEFAULT_GRID = SOURCE_DIR / "data" / "default_terrain.asc"


def server_binary() -> str:
    binary = os.environ.get("TF_SERVER", "")
    if not binary or not os.access(binary, os.X_OK):
        raise RuntimeError(f"set TF_SERVER to the tf-server binary (got {binary!r})")
    return binary


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class TfServer:
    """tf-server --listen 127.0.0.1:PORT --metrics-listen off [args], started and waited for
    (health SERVING); kill() (SIGKILL) or stop() (SIGTERM) it, or use it as a context manager.
    Its log goes to a temporary file, printed by log()."""

    def __init__(self, args: Sequence[str] = (), port: Optional[int] = None,
                 client_options: Optional[dict] = None,
                 preexec_fn: Optional[Callable[[], None]] = None) -> None:
        self.args = list(args)
        self.preexec_fn = preexec_fn  # run in the child before exec (resource limits)
        self.port = port
        self.client_options = dict(client_options or {})  # TerrainClient's, to check health
        self.process: Optional[subprocess.Popen] = None
        self._log = tempfile.NamedTemporaryFile(prefix="tf-server-", suffix=".log", delete=False)

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    def start(self, timeout: float = 20.0) -> "TfServer":
        fixed = self.port is not None
        for _ in range(1 if fixed else 5):  # a picked port may be taken meanwhile: pick again
            if not fixed:
                self.port = free_port()
            self.process = subprocess.Popen(
                [server_binary(), "--listen", self.address,
                 *([] if "--metrics-listen" in self.args else ["--metrics-listen", "off"]),
                 *self.args],
                stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT,
                preexec_fn=self.preexec_fn)
            deadline = time.monotonic() + timeout
            with TerrainClient(self.address, timeout=1.0, **self.client_options) as client:
                while time.monotonic() < deadline:
                    if self.process.poll() is not None:
                        break  # exited: the port was taken, or a bad argument
                    try:
                        client.wait_until_serving(timeout=0.5)
                        return self
                    except TerrainError:
                        pass
            if self.process.poll() is None:
                self.kill()
                raise RuntimeError(f"tf-server not SERVING after {timeout} s:\n{self.log()}")
        raise RuntimeError(f"tf-server exited with {self.process.returncode}:\n{self.log()}")

    def kill(self) -> None:
        """SIGKILL: no draining, connections drop."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(10)

    def pause(self) -> None:
        """SIGSTOP, returning once the process is stopped: it answers nothing more, but its
        connections stay up."""
        if self.process is None:
            return
        self.process.send_signal(signal.SIGSTOP)
        stat = Path(f"/proc/{self.process.pid}/stat")
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            # pid (comm) state ...: the state follows the last ')'.
            if stat.read_text().rsplit(")", 1)[1].split()[0] in ("T", "t"):
                return
            time.sleep(0.005)
        raise RuntimeError("tf-server did not stop on SIGSTOP")

    def stop(self) -> None:
        """SIGTERM (graceful), SIGKILL after 10 s."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.kill()

    @property
    def pid(self) -> int:
        assert self.process is not None
        return self.process.pid

    def rss_bytes(self) -> int:
        """Resident memory of the process now."""
        for line in Path(f"/proc/{self.pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
        raise RuntimeError("no VmRSS")

    def log(self) -> str:
        self._log.flush()
        return Path(self._log.name).read_text(errors="replace")

    def close(self) -> None:
        self.kill()
        self._log.close()
        os.unlink(self._log.name)

    def __enter__(self) -> "TfServer":
        return self.start() if self.process is None else self

    def __exit__(self, *exc: object) -> None:
        self.close()


def make_test_certs(folder: Path) -> Path:
    """scripts/make-test-certs into `folder`: ca.crt, server.*, client.*, stranger.*."""
    subprocess.run([str(SOURCE_DIR / "scripts" / "make-test-certs"), str(folder)], check=True,
                   stdout=subprocess.DEVNULL)
    return folder


def float32(value: float) -> float:
    """The value as the server stores it (heights are single precision)."""
    return struct.unpack("f", struct.pack("f", value))[0]


@dataclass
class AsciiGrid:
    """An ESRI ASCII grid (.asc): header and rows (north first); vertices at cell centres."""

    ncols: int
    nrows: int
    xll: float
    yll: float
    cellsize: float
    centre: bool  # xllcenter/yllcenter rather than xllcorner/yllcorner
    nodata: Optional[float]
    values: List[List[float]]

    @classmethod
    def read(cls, path: Path = DEFAULT_GRID) -> "AsciiGrid":
        header: dict = {}
        tokens: List[str] = []
        with open(path) as f:
            for line in f:
                parts = line.split()
                if parts and not header.get("_data") and parts[0][0].isalpha():
                    header[parts[0].lower()] = float(parts[1])
                    continue
                header["_data"] = True
                tokens.extend(parts)
        ncols, nrows = int(header["ncols"]), int(header["nrows"])
        centre = "xllcenter" in header
        values = [float(t) for t in tokens]
        assert len(values) == ncols * nrows, (len(values), ncols, nrows)
        return cls(ncols, nrows, header.get("xllcenter", header.get("xllcorner")),
                   header.get("yllcenter", header.get("yllcorner")), header["cellsize"], centre,
                   header.get("nodata_value"),
                   [values[r * ncols:(r + 1) * ncols] for r in range(nrows)])

    def vertex(self, row: int, col: int) -> Tuple[float, float]:
        """Plan position of the value at (row, col); row 0 is the northernmost."""
        half = 0.0 if self.centre else self.cellsize / 2
        return (self.xll + half + col * self.cellsize,
                self.yll + half + (self.nrows - 1 - row) * self.cellsize)

    def height(self, row: int, col: int) -> float:
        """The server's height at that vertex (NaN for NODATA)."""
        v = self.values[row][col]
        return math.nan if self.nodata is not None and v == self.nodata else float32(v)
