"""Follow's packed columns (EntityColumns, EntityResultColumns) to and from numpy arrays: the
rows a send_array() call made, their wire form with the hints, and the answer's check against
them. The follower holds its lock around both."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Set, Tuple

import grpc

from ._stubs import terrain_pb2
from .errors import TerrainError
from .model import TriangleRef

NO_TRIANGLE = 2**32 - 1  # EntityColumns.hint_triangle and GroundColumns.triangle for "none"


@dataclass
class _Columns:
    """A columnar request's rows (numpy arrays), as send_array made them."""

    entity_id: Any  # uint64
    sequence: Any  # uint64
    x: Any  # float64
    y: Any
    with_normals: bool


@dataclass(frozen=True)
class ColumnResults:
    """The answer to one send_array() call as numpy columns: row i answers the i-th update
    sent (rows already delivered, which only a misbehaving server can cause, are left out).
    ``triangle`` is -1 where there is none; ``position`` is where each entity is: as sent, or
    where a BLOCKED move stopped; ``normal`` is (n, 3) when the call asked for normals, else
    None. Triangles belong to the terrain ``pack_id`` (their resume hints)."""

    entity_id: Any
    sequence: Any
    status: Any
    height: Any
    triangle: Any
    tests: Any
    position: Any
    normal: Optional[Any]
    pack_id: int


def encode(rows: _Columns, out: "terrain_pb2.EntityColumns", stream_entities: Set[int],
           hints: Dict[int, TriangleRef]) -> None:
    """`rows` into `out`: an entity's first row on a stream (not in stream_entities, which it
    joins) carries its last triangle as the hint. One pack id for the hints (the first hint's;
    a hint of another terrain would be refused anyway), and one terrain version, their oldest
    (an older salt is only stricter)."""
    ids = rows.entity_id.tolist()
    out.entity_id.extend(ids)
    out.x.extend(rows.x.tolist())
    out.y.extend(rows.y.tolist())
    out.with_normals = rows.with_normals
    column: Optional[List[int]] = None
    for i, entity in enumerate(ids):
        if entity in stream_entities:
            continue
        stream_entities.add(entity)
        hint = hints.get(entity)
        if hint is None:
            continue
        if column is None:
            column = [NO_TRIANGLE] * len(ids)
            out.hint_pack_id = hint.pack_id
            out.hint_terrain_version = hint.terrain_version
        if hint.pack_id == out.hint_pack_id:
            column[i] = hint.triangle
            out.hint_terrain_version = min(out.hint_terrain_version, hint.terrain_version)
    if column is not None:
        out.hint_triangle.extend(column)


def decode(rows: _Columns, answer: "terrain_pb2.EntityResultColumns",
           last_delivered: Dict[int, int], hints: Dict[int, TriangleRef],
           terrain_version: int = 0) -> Tuple[ColumnResults, int]:
    """The answer to `rows` as ColumnResults, without the rows already delivered (by
    last_delivered, which it advances; hints take each row's triangle, salted with the
    answer's `terrain_version`), and how many rows it left out. Raises TerrainError when the
    answer is not the rows' shape."""
    import numpy as np

    ground = answer.ground
    n = len(rows.entity_id)
    if len(ground.status) != n or len(ground.height) != n or len(ground.triangle) != n:
        raise TerrainError(grpc.StatusCode.FAILED_PRECONDITION,
                           f"an answer with {len(ground.status)} rows for a message of {n} "
                           "column rows (a server without columnar Follow?)", "Follow")
    triangle = np.array(ground.triangle, dtype=np.int64)
    keep = np.ones(n, dtype=bool)
    for i, (entity, sequence) in enumerate(zip(rows.entity_id.tolist(), rows.sequence.tolist())):
        if sequence <= last_delivered.get(entity, 0):
            keep[i] = False
            continue
        last_delivered[entity] = sequence
        if triangle[i] != NO_TRIANGLE:
            hints[entity] = TriangleRef(ground.pack_id, int(triangle[i]), terrain_version)
    triangle[triangle == NO_TRIANGLE] = -1
    position = np.column_stack([rows.x, rows.y])
    if len(answer.stopped_row):
        stopped = np.array(answer.stopped_row, dtype=np.int64)
        position[stopped, 0] = answer.stopped_x
        position[stopped, 1] = answer.stopped_y
    normal = None
    if rows.with_normals:
        normal = np.column_stack([np.array(ground.normal_x), np.array(ground.normal_y),
                                  np.array(ground.normal_z)])[keep]
    result = ColumnResults(rows.entity_id[keep], rows.sequence[keep],
                           np.array(ground.status, dtype=np.int32)[keep],
                           np.array(ground.height, dtype=np.float64)[keep], triangle[keep],
                           np.array(ground.tests, dtype=np.int32)[keep], position[keep], normal,
                           ground.pack_id)
    return result, int(n - keep.sum())
