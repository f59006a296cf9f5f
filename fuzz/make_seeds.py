"""Writes the seed corpora of the fuzz targets into fuzz/corpus/NAME/seed-*: small inputs made
from real data (the bundled DEM, ../shared/data/terrain). scripts/fuzz runs it before fuzzing;
the seeds and what fuzzing found are committed, and the suite replays them.

Usage: python3 fuzz/make_seeds.py [TARGET ...]   (default: every target it knows)
"""

import math
import os
import random
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SHARED = os.path.join(ROOT, "..", "shared", "data", "terrain")


def proto_module():
    """terrain_pb2, generated from proto/ into a temporary folder."""
    out = tempfile.mkdtemp(prefix="terrain-seeds-")
    subprocess.run(["protoc", f"-I{ROOT}/proto", f"--python_out={out}",
                    "terrain/v1/terrain.proto"], check=True)
    sys.path.insert(0, out)
    from terrain.v1 import terrain_pb2  # noqa: E402
    return terrain_pb2


def write(target, name, data):
    folder = os.path.join(HERE, "corpus", target)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, f"seed-{name}"), "wb") as f:
        f.write(data)


def grid_header(path):
    header = {}
    with open(path) as f:
        for line in f:
            key, value = line.split()[:2]
            if not key[0].isalpha():
                break
            header[key.lower()] = float(value)
    return header


def server_requests():
    pb = proto_module()
    h = grid_header(os.path.join(ROOT, "data", "default_terrain.asc"))
    x0, y0 = h.get("xllcorner", h.get("xllcenter")), h.get("yllcorner", h.get("yllcenter"))
    x1, y1 = x0 + h["ncols"] * h["cellsize"], y0 + h["nrows"] * h["cellsize"]
    rng = random.Random(1)
    inside = lambda: (rng.uniform(x0, x1), rng.uniform(y0, y1))  # noqa: E731
    write("server_requests", "info", b"\x00")
    query = pb.QueryHeightsRequest()
    for _ in range(20):
        x, y = inside()
        query.points.add(x=x, y=y)
    query.points.add(x=math.nan, y=y0)
    query.points.add(x=x1 + 1000, y=y1)
    query.points.add(x=x0, y=y0)  # a corner vertex
    write("server_requests", "query", b"\x01" + query.SerializeToString())
    path = pb.SamplePathRequest(spacing=h["cellsize"] * 3)
    for _ in range(4):
        x, y = inside()
        path.vertices.add(x=x, y=y)
    write("server_requests", "path", b"\x02" + path.SerializeToString())
    follow = b"\x03"
    walkers = {e: inside() for e in range(1, 9)}
    for step in range(12):
        request = pb.FollowRequest()
        for e, (x, y) in walkers.items():
            x += rng.uniform(-1, 1) * h["cellsize"] * 0.3
            y += rng.uniform(-1, 1) * h["cellsize"] * 0.3
            walkers[e] = (x, y)
            u = request.updates.add(entity_id=e, sequence=step + 1, x=x, y=y)
            if step == 0 and e % 2:
                u.hint.pack_id = 0x1234
                u.hint.triangle = e * 100
        if step == 6:
            request.released_entity_ids.extend([2, 3])
        data = request.SerializeToString()
        follow += struct.pack("<H", len(data)) + data
    write("server_requests", "follow", follow)


TARGETS = {"server_requests": server_requests}


def main():
    wanted = sys.argv[1:] or list(TARGETS)
    for name in wanted:
        if name not in TARGETS:
            sys.exit(f"make_seeds: unknown target {name} (one of {', '.join(TARGETS)})")
        TARGETS[name]()
        print(f"make_seeds: {name}: {len(os.listdir(os.path.join(HERE, 'corpus', name)))} files")


if __name__ == "__main__":
    main()
