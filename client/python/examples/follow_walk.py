#!/usr/bin/env python3
"""Walks a few entities over the served terrain through a Follow stream and prints the ground
under each of them, step by step.

    scripts/run &                                  # tf-server on 127.0.0.1:50051
    python3 client/python/examples/follow_walk.py --entities 3 --steps 10

Each entity starts at a random point of the terrain's bounds and walks at a fixed speed towards
random waypoints; every step sends one FollowRequest with all entities' new positions.
"""

from __future__ import annotations

import argparse
import math
import random
import sys

from terrain_follow import DEFAULT_TARGET, LocateStatus, TerrainClient, TerrainError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", default=DEFAULT_TARGET, help="tf-server host:port "
                        f"(default {DEFAULT_TARGET})")
    parser.add_argument("--entities", type=int, default=4, help="walkers (default 4)")
    parser.add_argument("--steps", type=int, default=20, help="steps per walker (default 20)")
    parser.add_argument("--step-length", type=float, default=0.0,
                        help="plan distance per step, source units (default: 2 mean edges)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    args = parser.parse_args(argv)

    rng = random.Random(args.seed)
    try:
        with TerrainClient(args.server) as client:
            info = client.info()
            step = args.step_length or 2 * info.mean_edge_length
            unit = f" {info.vertical_unit}" if info.vertical_unit else ""
            print(f"{info.source_name}: {info.surface_triangle_count} triangles, x "
                  f"{info.min_x:.1f}..{info.max_x:.1f}, y {info.min_y:.1f}..{info.max_y:.1f}, "
                  f"locator {info.locator}; step {step:.1f}")

            def random_point() -> tuple[float, float]:
                return (rng.uniform(info.min_x, info.max_x), rng.uniform(info.min_y, info.max_y))

            positions = {e: random_point() for e in range(1, args.entities + 1)}
            targets = {e: random_point() for e in positions}
            with client.follower() as follower:
                for n in range(1, args.steps + 1):
                    for e, (x, y) in positions.items():
                        tx, ty = targets[e]
                        d = math.hypot(tx - x, ty - y)
                        if d <= step:
                            positions[e], targets[e] = (tx, ty), random_point()
                        else:
                            positions[e] = (x + (tx - x) * step / d, y + (ty - y) * step / d)
                    follower.send([(e, x, y) for e, (x, y) in positions.items()])
                    cells = []
                    for r in follower.results(timeout=10):
                        if r.status == LocateStatus.OK:
                            cells.append(f"#{r.entity_id} {r.height:8.2f}{unit} "
                                         f"({r.tests} tests)")
                        else:
                            cells.append(f"#{r.entity_id} {r.status.name}")
                    print(f"step {n:3d}: " + " | ".join(cells))
    except TerrainError as error:
        print(f"follow_walk: {args.server}: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
