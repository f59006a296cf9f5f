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
    columns = pb.QueryHeightsRequest(with_normals=True)  # the same points as packed columns
    columns.columns.x.extend(p.x for p in query.points)
    columns.columns.y.extend(p.y for p in query.points)
    write("server_requests", "query_columns", b"\x01" + columns.SerializeToString())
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
    follow = b"\x03"  # the walkers again as packed columns, one entity twice in a message
    for step in range(12):
        request = pb.FollowRequest()
        c = request.columns
        c.with_normals = step % 2 == 0
        for e, (x, y) in list(walkers.items()) + [(1, walkers[1])]:
            x += rng.uniform(-1, 1) * h["cellsize"] * 0.3
            y += rng.uniform(-1, 1) * h["cellsize"] * 0.3
            walkers[e] = (x, y)
            c.entity_id.append(e)
            c.x.append(x)
            c.y.append(y)
        if step == 0:
            c.hint_pack_id = 0x1234
            c.hint_triangle.extend(e * 100 for e in c.entity_id)
        data = request.SerializeToString()
        follow += struct.pack("<H", len(data)) + data
    write("server_requests", "follow_columns", follow)


def landxml_subset(path, faces_wanted=60):
    """A small LandXML made of the first faces of a real surface and the points they use, with
    the real file's header (CRS, units) kept: what a real TIN looks like, small enough to fuzz."""
    import re
    with open(path, "rb") as f:
        text = f.read().decode("latin-1")
    # The document's start (units, CRS) and the surface's opening, without what lies between
    # (the InfraModel file has 900 KB of alignments there).
    crs_end = text.index(">", text.index("<CoordinateSystem")) + 1
    if text[crs_end - 2] != "/":  # <CoordinateSystem ...>...</CoordinateSystem>
        crs_end = text.index("</CoordinateSystem>") + len("</CoordinateSystem>")
    surfaces = text[text.rindex("<Surfaces", 0, text.index("<Pnts>")):text.index("<Pnts>")]
    if "<SourceData>" in surfaces:  # breaklines and data points: not read, and large
        surfaces = (surfaces[:surfaces.index("<SourceData>")] +
                    surfaces[surfaces.index("</SourceData>") + len("</SourceData>"):])
    head = text[:crs_end] + "\n" + surfaces
    points = dict(re.findall(r'<P id="(\d+)"[^>]*>([^<]*)</P>', text))
    faces = re.findall(r"<F(?: [^>]*)?>([^<]*)</F>", text)[:faces_wanted]
    used = sorted({i for face in faces for i in face.split()}, key=int)
    body = "<Pnts>\n" + "".join(f'<P id="{i}">{points[i]}</P>\n' for i in used) + "</Pnts>\n"
    body += "<Faces>\n" + "".join(f"<F>{face}</F>\n" for face in faces) + "</Faces>\n"
    tail = "</Definition>\n</Surface>\n</Surfaces>\n</LandXML>\n"
    return (head + body + tail).encode("latin-1"), [points[i].split() for i in used], faces, used


def tin_readers():
    tins = [os.path.join(SHARED, "tin", name) for name in
            ("InfraModel_M3_Terrain.mm.xml", "qgis-landxml_3D_modell_underlag_skyfall_20230915.xml")]
    for n, path in enumerate(p for p in tins if os.path.exists(p)):
        xml, points, faces, used = landxml_subset(path)
        write("tin_readers", f"landxml-{n}", b"\x00" + xml)
        index = {pid: k + 1 for k, pid in enumerate(used)}
        # LandXML points are "N E Z": OBJ and PLY vertices are x y z.
        obj = "# from " + os.path.basename(path) + "\n"
        obj += "".join(f"v {p[1]} {p[0]} {p[2]}\n" for p in points)
        obj += "".join("f " + " ".join(str(index[i]) for i in face.split()) + "\n"
                       for face in faces)
        write("tin_readers", f"obj-{n}", b"\x01" + obj.encode())
        ply = ("ply\nformat ascii 1.0\ncomment from " + os.path.basename(path) +
               f"\nelement vertex {len(points)}\nproperty double x\nproperty double y\n"
               f"property double z\nelement face {len(faces)}\n"
               "property list uchar int vertex_indices\nend_header\n")
        ply += "".join(f"{p[1]} {p[0]} {p[2]}\n" for p in points)
        ply += "".join("3 " + " ".join(str(index[i] - 1) for i in face.split()) + "\n"
                       for face in faces)
        write("tin_readers", f"ply-ascii-{n}", b"\x02" + ply.encode())
        binary = ("ply\nformat binary_little_endian 1.0\n"
                  f"element vertex {len(points)}\nproperty double x\nproperty double y\n"
                  f"property double z\nelement face {len(faces)}\n"
                  "property list uchar int vertex_indices\nend_header\n").encode()
        for p in points:
            binary += struct.pack("<ddd", float(p[1]), float(p[0]), float(p[2]))
        for face in faces:
            ids = [index[i] - 1 for i in face.split()]
            binary += struct.pack("<B3i", 3, *ids)
        write("tin_readers", f"ply-binary-{n}", b"\x02" + binary)


def ascii_crop(path, columns, rows):
    """The first rows x columns of an ESRI ASCII grid, header rewritten."""
    with open(path) as f:
        lines = f.read().splitlines()
    header = [l for l in lines[:6] if l.split()[0][0].isalpha()]
    data = lines[len(header):]
    keys = {l.split()[0].lower(): l for l in header}
    cell = float(keys["cellsize"].split()[1])
    nrows = int(keys["nrows"].split()[1])
    yll = float((keys.get("yllcorner") or keys["yllcenter"]).split()[1]) + (nrows - rows) * cell
    out = [f"ncols {columns}", f"nrows {rows}", keys.get("xllcorner") or keys["xllcenter"],
           f"yllcorner {yll}", keys["cellsize"]]
    if "nodata_value" in keys:
        out.append(keys["nodata_value"])
    out += [" ".join(row.split()[:columns]) for row in data[:rows]]
    return "\n".join(out) + "\n"


def grid_readers():
    asc = ascii_crop(os.path.join(ROOT, "data", "default_terrain.asc"), 24, 18).encode()
    write("grid_readers", "core-asc", b"\x00" + asc)
    write("grid_readers", "gdal-asc", b"\x01" + asc)
    tif = os.path.join(SHARED, "dem", "terra_elev.tif")  # 8 KB of real SRTM, with nodata
    if os.path.exists(tif):
        with open(tif, "rb") as f:
            write("grid_readers", "gdal-geotiff", b"\x02" + f.read())
    xml, points, faces, used = landxml_subset(
        os.path.join(SHARED, "tin", "InfraModel_M3_Terrain.mm.xml"), 30)
    where = {pid: (float(p[1]), float(p[0]), float(p[2])) for pid, p in zip(used, points)}
    features = []
    for face in faces:
        ring = [list(where[i]) for i in face.split()]
        features.append({"type": "Feature", "properties": {},
                         "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]}})
    import json
    geojson = json.dumps({"type": "FeatureCollection", "features": features}).encode()
    write("grid_readers", "ogr-geojson", b"\x03" + geojson)


def pack_image(folder):
    """A pack folder as pack_fuzz reads it: payloads (each file after its 4096-byte header)."""
    def payload(name):
        with open(os.path.join(folder, name), "rb") as f:
            return f.read()[4096:]
    shards = sorted(n for n in os.listdir(folder) if n.startswith("shard-"))
    second = "grid.tfp" if os.path.exists(os.path.join(folder, "grid.tfp")) else "index.tfp"
    image = b""
    for data in [payload("manifest.tfp"), payload(second)] + [payload(n) for n in shards]:
        image += struct.pack("<I", len(data)) + data
    return image


def pack():
    tf_pack = os.environ.get("TF_PACK", os.path.join(ROOT, "build", "loader", "tf_pack", "tf-pack"))
    if not os.access(tf_pack, os.X_OK):
        sys.exit(f"make_seeds: pack needs tf-pack (TF_PACK, or build it at {tf_pack})")
    work = tempfile.mkdtemp(prefix="terrain-seeds-")
    grid = os.path.join(work, "grid.asc")
    with open(grid, "w") as f:
        f.write(ascii_crop(os.path.join(ROOT, "data", "default_terrain.asc"), 40, 30))
    small = os.path.join(work, "small.asc")
    with open(small, "w") as f:
        f.write(ascii_crop(os.path.join(ROOT, "data", "default_terrain.asc"), 16, 12))
    # (name, input, options, modes): shards pad to 4096 ids, so images are 100s of KB.
    for name, source, extra, modes in (
            ("grid", grid, ["--layout", "mesh"], (0, 1)),
            ("grid-layout", grid, ["--layout", "grid"], (0, 1)),
            ("tin", grid, ["--tin-triangles", "200"], (0, 1)),
            ("two-shards", small, ["--layout", "mesh", "--shard-size", "700"], (1,))):
        out = os.path.join(work, name + ".pack")
        subprocess.run([tf_pack, "build", source, "-o", out] + extra, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        image = pack_image(out)
        for mode in modes:
            write("pack", f"{name}-{'fixed-up' if mode else 'raw'}", bytes([mode]) + image)


TARGETS = {"server_requests": server_requests, "tin_readers": tin_readers,
           "grid_readers": grid_readers, "pack": pack}


def main():
    wanted = sys.argv[1:] or list(TARGETS)
    for name in wanted:
        if name not in TARGETS:
            sys.exit(f"make_seeds: unknown target {name} (one of {', '.join(TARGETS)})")
        TARGETS[name]()
        print(f"make_seeds: {name}: {len(os.listdir(os.path.join(HERE, 'corpus', name)))} files")


if __name__ == "__main__":
    main()
