"""The run's JSON as the report reads it (Data), the locators' names and roles, and the small
formatting helpers every section uses."""

import json
import math
import os


LOCATOR_ORDER = ["nas", "nas-grid", "nas-zones", "qota", "qota-local", "embree", "bullet-mesh",
                 "bullet-heightfield", "cgal", "grid-index", "brute"]

# Floors, not alternatives: the O(1) cell lookup of a raster (no session, no blocked rule), the
# mark nas-grid is held to (issue: within 2x). Left out of the locator tables and "fastest".
FLOORS = ("grid-cell",)
# Libraries that expose no triangle-test count (the ray casters, CGAL): left out of the
# tests-per-query tables and plots.
UNCOUNTED = ("embree", "bullet-mesh", "bullet-heightfield", "cgal")
LOCATOR_ROLE = {
    "grid-cell": "the O(1) cell lookup of a raster: the floor nas-grid is held to (DEMs only)",
    "nas": "ours: the last triangle, then a directed walk; the grid index for long jumps",
    "nas-grid": "ours on a raster's grid layout: the last triangle, then the cell by arithmetic "
                "(DEMs only)",
    "nas-zones": "the paper's neighbouring area search (zones 1-3, then the path)",
    "qota": "QOTA: a quadtree from the root every query",
    "qota-local": "the paper's improved QOTA: the last triangle first",
    "embree": "Embree 3 vertical ray cast (collision detection)",
    "bullet-mesh": "Bullet 3 btBvhTriangleMeshShape, a vertical ray test (a physics engine's mesh)",
    "bullet-heightfield": "Bullet 3 btHeightfieldTerrainShape, a vertical ray test (DEMs only)",
    "cgal": "CGAL's constrained triangulation, locate() hinted with the last face",
    "grid-index": "a uniform grid of buckets, every query from scratch",
    "brute": "every triangle in index order (collision detection without a structure)",
}


def read_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def fmt(value, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if abs(value) >= 1000:
        return f"{value:,.0f}"
    if abs(value) >= 100:
        return f"{value:.0f}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    return f"{value:.{digits}f}"


def size_label(n):
    if n >= 1_000_000:
        return f"~{n / 1e6:.0f}M" if abs(n / 1e6 - round(n / 1e6)) < 0.05 else f"{n / 1e6:.1f}M"
    if n >= 100_000:
        return f"~{n / 1e3:.0f}k"
    return f"{n:,}"


class Data:
    """The run's rows, indexed: (dem label, kind, target size, locator, R) -> row."""

    def __init__(self, out):
        with open(os.path.join(out, "run.json")) as f:
            self.run = json.load(f)
        self.rows = []
        self.benches = self.run.get("tf_bench", [])
        for bench in self.benches:
            for row in read_jsonl(os.path.join(out, bench["rows_file"])):
                row["dem_label"] = bench["label"]
                row["primary"] = bench["primary"]
                row["target"] = min(bench["sizes"], key=lambda s: abs(math.log(
                    max(row["triangles"], 1) / s)))
                self.rows.append(row)
        self.index = {(r["dem_label"], r["kind"], r["target"], r["locator"], r["step_ratio"]): r
                      for r in self.rows}
        primary = [b for b in self.benches if b["primary"]]
        self.primary = primary[0]["label"] if primary else None
        self.ratios = sorted({r["step_ratio"] for r in self.rows})
        self.locators = [l for l in LOCATOR_ORDER if any(r["locator"] == l for r in self.rows)]
        self.floors = [l for l in FLOORS if any(r["locator"] == l for r in self.rows)]
        # Per kind: nas-grid and bullet-heightfield answer on DEMs only.
        self.kind_locators = {k: [l for l in self.locators
                                  if any(r["locator"] == l and r["kind"] == k for r in self.rows)]
                              for k in ("tin", "dem")}
        self.loadtest = None
        lt = self.run.get("loadtest", {})
        if lt.get("file") and os.path.exists(os.path.join(out, lt["file"])):
            with open(os.path.join(out, lt["file"])) as f:
                self.loadtest = json.load(f)

    def get(self, kind, size, locator, ratio, dem=None):
        return self.index.get((dem or self.primary, kind, size, locator, ratio))

    def value(self, kind, size, locator, ratio, field, dem=None):
        row = self.get(kind, size, locator, ratio, dem)
        return row[field] if row else None

    def sizes(self, dem=None, kind=None):
        dem = dem or self.primary
        return sorted({r["target"] for r in self.rows if r["dem_label"] == dem
                       and (kind is None or r["kind"] == kind)})

    def terrains(self):
        seen = {}
        for r in self.rows:
            seen.setdefault((r["dem_label"], r["kind"], r["target"]), r)
        return [seen[k] for k in sorted(seen, key=lambda k: (not seen[k]["primary"], k[0],
                                                              k[1], k[2]))]

    def ratio_near(self, wanted):
        return min(self.ratios, key=lambda r: abs(math.log(r / wanted))) if self.ratios else None

    def paper_size(self, wanted=13346):
        sizes = self.sizes()
        return min(sizes, key=lambda s: abs(math.log(s / wanted))) if sizes else None


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def ratio_text(a, b):
    """'3.2x' for a / b."""
    if not a or not b:
        return "-"
    return f"{a / b:.1f}x" if a / b >= 1.95 else f"{a / b:.2f}x"

TIE = 0.05  # ns per query within 5% of the fastest: a tie on a shared machine


def fastest(data, kind, size, ratio, candidates=None):
    """(the fastest locator, its ns, every locator within TIE of it) or None."""
    times = [(data.value(kind, size, loc, ratio, "ns_per_query"), loc)
             for loc in candidates or data.locators]
    times = sorted((ns, loc) for ns, loc in times if ns is not None)
    if not times:
        return None
    best_ns, best = times[0]
    return best, best_ns, [loc for ns, loc in times if ns <= best_ns * (1 + TIE)]


def winners_text(b):
    """'`nas`', or '`nas` and `nas-zones` (within 5%)'."""
    names = [f"`{loc}`" for loc in b[2]]
    if len(names) == 1:
        return names[0]
    return (", ".join(names[:-1]) + " and " + names[-1] + f" (within {100 * TIE:.0f}%)")
