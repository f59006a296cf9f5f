"""Follower: terrain following over one Follow stream, resumed across broken connections.

The follower numbers each entity's updates 1, 2, 3, ... and keeps, per entity, the sequence of
the last result it delivered and the last triangle the server reported. Every FollowRequest
stays pending until its FollowResponse arrives. When the stream breaks with a transient status
(UNAVAILABLE, ...) the follower opens a new stream (exponential backoff, up to
`reconnect_timeout` seconds without an answer), sends the pending requests again, each entity's
first update on the new stream carrying its last triangle as the hint (so the server resumes
from there instead of searching), and drops any result whose sequence is not above the last
one delivered for its entity. So every update is answered exactly once, in order per entity.
Permanent errors (INVALID_ARGUMENT for a batch over the limit, RESOURCE_EXHAUSTED for too many
entities, ...) end the follower: the next call raises them as TerrainError.
"""

from __future__ import annotations

import logging
import queue
import random
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import (TYPE_CHECKING, Any, Callable, Deque, Dict, FrozenSet, Iterable, Iterator,
                    List, Optional, Set, Tuple, Union)

import grpc

from ._stubs import terrain_pb2
from .columns import NO_TRIANGLE, ColumnResults, _Columns, decode, encode  # noqa: F401
from .errors import TerrainError
from .model import EntityResult, Footprint, Frame, TriangleRef, frame_proto
from .retry import RETRIED_CODES, advise_retry, retry_pushback

if TYPE_CHECKING:
    from .client import TerrainClient

log = logging.getLogger(__name__)

Update = Union[Tuple[int, float, float], Tuple[int, float, float, float]]
"""(entity_id, x, y), or (entity_id, x, y, heading) for a body (heading in radians
counter-clockwise from +x): an entity's new plan position."""

# Statuses after which the follower reconnects and resends (retry.py, the same table as the C++
# Follower's); RESOURCE_EXHAUSTED is retried when the server sent a pushback.
DEFAULT_RETRY_CODES: FrozenSet[grpc.StatusCode] = RETRIED_CODES


def _transient(code: grpc.StatusCode, pushback: Optional[float],
               retry_codes: FrozenSet[grpc.StatusCode]) -> Tuple[bool, float]:
    if code in retry_codes:
        return True, pushback or 0.0
    return advise_retry(code, pushback)

_END = object()  # ends a stream's request iterator (half-close)


@dataclass
class _Request:
    """One FollowRequest as the caller made it; resent as is on a new stream."""

    # (entity_id, sequence, x, y, heading, declare: the update carries the entity's footprint)
    updates: List[Tuple[int, int, float, float, float, bool]]
    released: List[int]
    columns: Optional[_Columns] = None

    @property
    def count(self) -> int:
        return len(self.columns.entity_id) if self.columns is not None else len(self.updates)


@dataclass
class _Stream:
    """One Follow call: its request queue and the entities it has sessions for."""

    requests: "queue.SimpleQueue[object]" = field(default_factory=queue.SimpleQueue)
    entities: Set[int] = field(default_factory=set)
    call: Optional[grpc.Call] = None

    def __iter__(self) -> Iterator[terrain_pb2.FollowRequest]:
        while True:
            item = self.requests.get()
            if item is _END:
                return
            yield item  # type: ignore[misc]


class Follower:
    """Follows entities over the terrain through the Follow stream.

    Args:
        client: the TerrainClient whose channel the stream uses.
        on_result: called with each EntityResult, in order, on the follower's thread (keep it
            short; an exception from it ends the follower and is raised by the next call).
            None: results are queued for results() / iteration.
        on_columns: the same for the answers of send_array(), each a ColumnResults. None: they
            are queued for column_results().
        reconnect_timeout: give up (raise TerrainError with the last transient status) after
            this many seconds of a broken stream without an answer.
        initial_backoff, max_backoff: delay before the first reconnect attempt and its cap (it
            doubles per failed attempt, with jitter).
        retry_codes: the statuses treated as transient.
        answer_timeout: a stream with updates in flight and no answer for this many seconds is
            cancelled and its updates resent on a new one (a replica cut off behind a proxy
            leaves the connection open and silent); None: wait for ever.

    Typical use::

        with client.follower() as follower:
            follower.send([(1, x1, y1), (2, x2, y2)])
            for result in follower.results():  # until every sent update is delivered
                print(result.entity_id, result.sequence, result.height)

    Thread-safe: send() from any threads; results are delivered in the order the server
    answers (per entity: the order of its updates).
    """

    def __init__(self, client: "TerrainClient", *,
                 on_result: Optional[Callable[[EntityResult], None]] = None,
                 reconnect_timeout: float = 30.0, initial_backoff: float = 0.05,
                 max_backoff: float = 2.0,
                 retry_codes: Iterable[grpc.StatusCode] = DEFAULT_RETRY_CODES,
                 answer_timeout: Optional[float] = 10.0, frame: Frame = None,
                 dataset: Optional[str] = None,
                 on_columns: Optional[Callable[["ColumnResults"], None]] = None) -> None:
        self._client = client
        # Every message carries the frame and the dataset, so a stream opened after a reconnect
        # has them from its first message.
        self._frame = frame_proto(frame)
        self._dataset = dataset or ""
        self._on_result = on_result
        self._on_columns = on_columns
        self._reconnect_timeout = reconnect_timeout
        self._initial_backoff = initial_backoff
        self._max_backoff = max_backoff
        self._retry_codes = frozenset(retry_codes)
        self._cond = threading.Condition()
        self._last_sent: Dict[int, int] = {}  # entity -> last sequence assigned
        self._last_delivered: Dict[int, int] = {}  # entity -> last sequence delivered
        self._hints: Dict[int, TriangleRef] = {}  # entity -> last triangle reported
        # A body's footprint; it goes with the entity's first update on every stream, and with
        # the first one sent after it was declared (_declare).
        self._footprints: Dict[int, "terrain_pb2.Footprint"] = {}
        self._declare: Set[int] = set()
        self._pending: Deque[_Request] = deque()  # sent, not yet answered, in order
        self._results: Deque[EntityResult] = deque()  # delivered, for results()
        self._column_results: Deque[ColumnResults] = deque()  # for column_results()
        self._stream: Optional[_Stream] = None
        self._error: Optional[BaseException] = None
        self._closing = False
        self._cancelled = False
        self.reconnects = 0  # reconnect attempts after broken streams
        self.duplicates_dropped = 0  # results dropped as already delivered
        self.delivered = 0  # results delivered
        # The highest terrain version answered: every message carries it as
        # min_terrain_version, so a replica behind it (a failover) refuses and the message is
        # resent, never answered from older ground.
        self.terrain_version = 0
        self.stalls = 0  # streams cancelled for answer_timeout
        self._answer_timeout = answer_timeout
        self._progress_at = time.monotonic()  # the last answer, or a send into an empty queue
        self._thread = threading.Thread(target=self._run, name="terrain-follower", daemon=True)
        self._thread.start()
        if answer_timeout:
            threading.Thread(target=self._watch, name="terrain-follower-watch",
                             daemon=True).start()
        client._register(self)

    # ---- the caller's side ----------------------------------------------------------------

    def send(self, updates: Iterable[Update]) -> List[int]:
        """Sends one FollowRequest with `updates` ((entity_id, x, y) each, processed in order)
        and returns the sequence numbers assigned to them. Does not wait for the answers.

        Raises the follower's error if it has failed (TerrainError), ValueError if closed.
        More updates than TerrainInfo.max_batch_updates make the server end the stream with
        INVALID_ARGUMENT, which the next call raises.
        """
        with self._cond:
            self._check_usable()
            batch = []
            for update in updates:
                entity_id, x, y = update[0], update[1], update[2]
                heading = float(update[3]) if len(update) > 3 else 0.0  # type: ignore[misc]
                entity = int(entity_id)
                if entity < 0:
                    raise ValueError(f"entity id {entity_id} is negative (ids are uint64)")
                sequence = self._last_sent.get(entity, 0) + 1
                self._last_sent[entity] = sequence
                declare = entity in self._declare
                self._declare.discard(entity)
                batch.append((entity, sequence, float(x), float(y), heading, declare))
            self._submit(_Request(batch, []))
            return [u[1] for u in batch]

    def declare_body(self, entity_id: int, footprint: Footprint) -> None:
        """Makes the entity a body with `footprint`: its next update declares it, and its first
        update on every new stream again (after a reconnect), so the body outlives the stream.
        Its results carry ``EntityResult.body``. Bodies update through send() only (rows); a
        footprint the server cannot follow ends the follower with INVALID_ARGUMENT."""
        with self._cond:
            self._check_usable()
            entity = int(entity_id)
            self._footprints[entity] = footprint.to_proto()
            self._declare.add(entity)

    def send_array(self, entity_ids: Any, xy: Any, *, normals: bool = False) -> Any:
        """Sends one FollowRequest as packed columns (EntityColumns): entity entity_ids[i]
        moves to xy[i] (an (n, 2) array), in order. Returns the sequence numbers assigned (a
        numpy array). Its answer is one ColumnResults (on_columns, or column_results()), with
        the normal columns when ``normals``. Otherwise as send(). Needs numpy."""
        import numpy as np  # only the columnar calls need it

        ids = np.asarray(entity_ids, dtype=np.uint64).reshape(-1)
        points = np.asarray(xy, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) != len(ids):
            raise ValueError(f"xy must have shape ({len(ids)}, 2), not {points.shape}")
        with self._cond:
            self._check_usable()
            sequences = np.empty(len(ids), dtype=np.uint64)
            last = self._last_sent
            for i, entity in enumerate(ids.tolist()):
                sequence = last.get(entity, 0) + 1
                last[entity] = sequence
                sequences[i] = sequence
            self._submit(_Request([], [], _Columns(ids, sequences, points[:, 0].copy(),
                                                   points[:, 1].copy(), normals)))
            return sequences

    def column_results(self, timeout: Optional[float] = None) -> Iterator[ColumnResults]:
        """Yields the answers of send_array() (when there is no on_columns callback) until
        every update sent so far has been delivered; as results() otherwise."""
        return self._drain(self._column_results, timeout, "column_results")

    def _drain(self, delivered: Deque[Any], timeout: Optional[float],
               what: str) -> Iterator[Any]:
        """Yields from `delivered` until every update sent so far has been delivered; raises
        TimeoutError after `timeout` seconds without one, or the follower's error once the
        deliveries before it are yielded."""
        while True:
            deadline = None if timeout is None else time.monotonic() + timeout
            with self._cond:
                while not delivered and self._pending and self._error is None:
                    if not self._wait(deadline):
                        raise TimeoutError(f"Follower.{what}: nothing delivered for {timeout} s "
                                           f"({self.pending_updates} updates unanswered)")
                if delivered:
                    item = delivered.popleft()
                elif self._error is not None:
                    raise self._error
                else:
                    return
            yield item

    def release(self, entity_ids: Iterable[int]) -> None:
        """Tells the server to free these entities' sessions (after the updates sent so far)
        and forgets their hints and footprints. Sequence numbers keep counting if an id is used
        again."""
        with self._cond:
            self._check_usable()
            ids = [int(e) for e in entity_ids]
            for entity in ids:
                self._hints.pop(entity, None)
                self._footprints.pop(entity, None)
                self._declare.discard(entity)
            self._submit(_Request([], ids))

    def flush(self, timeout: Optional[float] = None) -> None:
        """Waits until every update sent so far has been answered (and delivered). Raises the
        follower's error, or TimeoutError after `timeout` seconds."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while self._pending and self._error is None:
                if not self._wait(deadline):
                    raise TimeoutError(f"Follower.flush: {self.pending_updates} updates still "
                                       f"unanswered after {timeout} s")
            if self._error is not None:
                raise self._error

    def results(self, timeout: Optional[float] = None) -> Iterator[EntityResult]:
        """Yields delivered results (when there is no on_result callback) until every update
        sent so far has been delivered. `timeout`: the longest wait for one result
        (TimeoutError). Raises the follower's error once the results before it are yielded."""
        return self._drain(self._results, timeout, "results")

    def __iter__(self) -> Iterator[EntityResult]:
        return self.results()

    @property
    def pending_updates(self) -> int:
        """Updates sent and not yet answered."""
        with self._cond:
            return sum(r.count for r in self._pending)

    @property
    def error(self) -> Optional[BaseException]:
        """The error that ended the follower, if any."""
        return self._error

    def hint(self, entity_id: int) -> Optional[TriangleRef]:
        """The last triangle the server reported for the entity (its resume hint)."""
        with self._cond:
            return self._hints.get(entity_id)

    def last_sequence(self, entity_id: int) -> int:
        """The sequence of the entity's last delivered result (0: none yet)."""
        with self._cond:
            return self._last_delivered.get(entity_id, 0)

    def close(self, timeout: float = 5.0) -> None:
        """Half-closes the stream and waits up to `timeout` seconds for the answers still
        pending (delivered as usual; reconnecting if need be), then cancels the stream. Does
        not raise the follower's error (flush() does)."""
        if threading.current_thread() is self._thread:
            raise RuntimeError("Follower.close() from its own on_result callback")
        with self._cond:
            self._closing = True
            if self._stream is not None:
                self._stream.requests.put(_END)
            self._cond.notify_all()
        self._thread.join(timeout)
        if self._thread.is_alive():
            with self._cond:
                self._cancelled = True
                call = self._stream.call if self._stream is not None else None
                self._cond.notify_all()
            if call is not None:
                call.cancel()
            self._thread.join(2.0)

    def __enter__(self) -> "Follower":
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close()
        if exc_type is None and self._error is not None:
            raise self._error

    # ---- internals (self._cond held where noted) ----------------------------------------

    def _check_usable(self) -> None:  # held
        if self._error is not None:
            raise self._error
        if self._closing:
            raise ValueError("Follower is closed")

    def _wait(self, deadline: Optional[float]) -> bool:  # held; False on timeout
        if deadline is None:
            self._cond.wait()
            return True
        remaining = deadline - time.monotonic()
        return remaining > 0 and (self._cond.wait(remaining) or time.monotonic() < deadline)

    def _submit(self, request: _Request) -> None:  # held
        if not self._pending:
            self._progress_at = time.monotonic()  # the answer clock starts here
        self._pending.append(request)
        if self._stream is not None:
            self._stream.requests.put(self._message(request, self._stream))
        self._cond.notify_all()

    def _message(self, request: _Request, stream: _Stream) -> terrain_pb2.FollowRequest:  # held
        """The wire form of `request` on `stream`: an entity's first update on a stream
        carries the entity's last triangle as the hint (the stream has no session yet)."""
        message = terrain_pb2.FollowRequest(dataset=self._dataset,
                                            min_terrain_version=self.terrain_version)
        if self._frame is not None:
            message.frame.CopyFrom(self._frame)
        if request.columns is not None:
            self._columns_message(request.columns, message.columns, stream)
        for entity, sequence, x, y, heading, declare in request.updates:
            update = message.updates.add(entity_id=entity, sequence=sequence, x=x, y=y,
                                         heading=heading)
            footprint = self._footprints.get(entity)
            first_on_stream = entity not in stream.entities
            if footprint is not None and (first_on_stream or declare):
                update.footprint.CopyFrom(footprint)
            if first_on_stream:
                stream.entities.add(entity)
                hint = self._hints.get(entity)
                if hint is not None:
                    update.hint.CopyFrom(hint.to_proto())
        for entity in request.released:
            message.released_entity_ids.append(entity)
            stream.entities.discard(entity)
        return message

    def _columns_message(self, rows: _Columns, out: "terrain_pb2.EntityColumns",
                         stream: _Stream) -> None:  # held
        """As _message for columns (columns.encode)."""
        encode(rows, out, stream.entities, self._hints)

    def _deliver_columns(self, request: _Request, answer: "terrain_pb2.EntityResultColumns",
                         terrain_version: int) -> ColumnResults:  # held
        """Checks a columnar answer against its request (columns.decode) and counts it."""
        assert request.columns is not None
        result, dropped = decode(request.columns, answer, self._last_delivered, self._hints,
                                 terrain_version)
        self.duplicates_dropped += dropped
        self.delivered += len(result.entity_id)
        return result

    def _open_stream(self) -> _Stream:  # held
        stream = _Stream()
        for request in self._pending:
            stream.requests.put(self._message(request, stream))
        if self._closing:
            stream.requests.put(_END)
        self._stream = stream
        return stream

    def _fail(self, error: BaseException) -> None:
        with self._cond:
            if self._error is None:
                self._error = error
            self._cond.notify_all()

    def _deliver(self, response: terrain_pb2.FollowResponse) -> None:
        fresh: List[EntityResult] = []
        columns: Optional[ColumnResults] = None
        with self._cond:
            self._progress_at = time.monotonic()
            self.terrain_version = max(self.terrain_version, response.terrain_version)
            request = self._pending.popleft() if self._pending else None
            if request is not None and request.columns is not None:
                columns = self._deliver_columns(request, response.columns,
                                                response.terrain_version)
                if self._on_columns is None:
                    self._column_results.append(columns)
                self._cond.notify_all()
            for r in response.results:
                if r.sequence <= self._last_delivered.get(r.entity_id, 0):
                    self.duplicates_dropped += 1
                    continue
                self._last_delivered[r.entity_id] = r.sequence
                result = EntityResult.from_proto(r)
                if result.triangle is not None:
                    self._hints[r.entity_id] = result.triangle
                fresh.append(result)
            self.delivered += len(fresh)
            if self._on_result is None:
                self._results.extend(fresh)
            self._cond.notify_all()
        if self._on_result is not None:
            for result in fresh:
                self._on_result(result)
        if columns is not None and self._on_columns is not None:
            self._on_columns(columns)

    def _sleep(self, seconds: float) -> bool:
        """Sleeps unless cancelled; False when cancelled."""
        deadline = time.monotonic() + seconds
        with self._cond:
            while not self._cancelled:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return True
                self._cond.wait(remaining)
            return False

    def _wait_for_channel(self, seconds: float) -> None:
        """Lets the channel connect (up to `seconds`) before the next attempt."""
        ready = grpc.channel_ready_future(self._client.channel)
        deadline = time.monotonic() + seconds
        try:
            while not self._cancelled and time.monotonic() < deadline:
                try:
                    ready.result(timeout=min(0.25, max(deadline - time.monotonic(), 0.01)))
                    return
                except grpc.FutureTimeoutError:
                    pass
        finally:
            ready.cancel()

    def _watch(self) -> None:
        """Cancels a stream that has updates in flight and has answered nothing for
        answer_timeout; _run then resends them on a new stream (CANCELLED is transient)."""
        period = max(0.01, self._answer_timeout / 4)
        while True:
            with self._cond:
                if self._error is not None or self._cancelled or (
                        self._closing and not self._pending):
                    return
                call = None
                if (self._pending and self._stream is not None and self._stream.call is not None
                        and time.monotonic() - self._progress_at > self._answer_timeout):
                    call = self._stream.call
                    self.stalls += 1
                    self._progress_at = time.monotonic()
            if call is not None:
                call.cancel()
            time.sleep(period)

    def _run(self) -> None:
        try:
            self._follow()
        except BaseException as error:  # a bug here or in on_result: surface it to the caller
            log.exception("terrain follower stopped")
            self._fail(error)
            with self._cond:
                call = self._stream.call if self._stream is not None else None
            if call is not None:
                call.cancel()
        finally:
            with self._cond:
                if self._stream is not None:
                    self._stream.requests.put(_END)
                    self._stream = None
                self._cond.notify_all()

    def _follow(self) -> None:
        broken_since: Optional[float] = None
        attempt = 0
        while True:
            with self._cond:
                while not self._pending and not self._closing and not self._cancelled:
                    self._cond.wait()  # open a stream only when there is something to send
                if self._cancelled or (self._closing and not self._pending):
                    return
                stream = self._open_stream()
            try:
                call = self._client.stub.Follow(iter(stream))
                with self._cond:
                    stream.call = call
                    if self._cancelled:  # close() gave up while the call was being made
                        call.cancel()
                for response in call:
                    broken_since, attempt = None, 0
                    self._deliver(response)
                status: Optional[grpc.RpcError] = None
            except grpc.RpcError as error:
                status = error
            finally:
                with self._cond:
                    stream.requests.put(_END)  # ends the dead call's request iterator
                    if self._stream is stream:
                        self._stream = None
            if status is None:  # the server (or our half-close) ended the stream cleanly
                with self._cond:
                    unanswered = len(self._pending)
                if not unanswered:
                    continue
                code = grpc.StatusCode.UNAVAILABLE  # ended early: resend, with backoff
                details = f"the stream ended with {unanswered} requests unanswered"
                pushback = None
            else:
                code = status.code() if isinstance(status, grpc.Call) else grpc.StatusCode.UNKNOWN
                details = status.details() if isinstance(status, grpc.Call) else str(status)
                pushback = (retry_pushback(status.trailing_metadata())
                            if isinstance(status, grpc.Call) else None)
            with self._cond:
                if self._cancelled:
                    return
            retry, least_wait = _transient(code, pushback, self._retry_codes)
            if not retry:
                self._fail(TerrainError(code, details or "", "Follow"))
                return
            now = time.monotonic()
            broken_since = now if broken_since is None else broken_since
            if now - broken_since > self._reconnect_timeout:
                self._fail(TerrainError(code, f"{details} (gave up reconnecting after "
                                              f"{self._reconnect_timeout} s)", "Follow"))
                return
            attempt += 1
            delay = max(least_wait,
                        min(self._max_backoff, self._initial_backoff * 2 ** (attempt - 1)))
            log.info("terrain follower: stream broken (%s: %s), reconnecting in %.2f s",
                     code.name, details, delay)
            if not self._sleep(delay * random.uniform(0.5, 1.0)):
                return
            self._wait_for_channel(
                max(0.0, broken_since + self._reconnect_timeout - time.monotonic()))
            with self._cond:
                self.reconnects += 1
