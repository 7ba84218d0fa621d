"""Pairing messages by stamp (no messages here, only stamps and payloads).

Every stream is a :class:`StampedBuffer`: sorted by stamp, bounded by ``depth``, each
lookup a bisection, whatever is kept. The wrench is required: a JointState whose wrench has
not come waits until :meth:`WrenchPairing.expire` lets it go. The optional sensors (IMU,
load cells, swivel encoders) never hold a JointState up: :class:`SensorPairing` is asked
for a reading when the JointState is solved, and one that has not come is left out.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from typing import Generic, TypeVar

from ..typing_ import FloatArray

#: A value kept by stamp: a wrench, a sensor's reading, a waiting JointState.
V = TypeVar('V')
#: How an optional sensor is paired (``<sensor>.pairing``).
SENSOR_PAIRINGS = ('stamped', 'latest', 'off')


class StampedBuffer(Generic[V]):
    """Values by stamp (integer nanoseconds), the newest ``depth`` kept.

    Parameters
    ----------
    depth : int
        Most values kept.
    """

    def __init__(self, depth: int) -> None:
        self.depth = depth
        self.stamps: list[int] = []
        self._values: dict[int, V] = {}

    def __len__(self) -> int:
        return len(self.stamps)

    def add(self, stamp: int, value: V) -> None:
        """Keep ``value`` at ``stamp`` (replacing one of the same stamp); the oldest goes
        beyond ``depth``, which may be this one (older than every value kept)."""
        if stamp not in self._values:
            bisect.insort(self.stamps, stamp)
        self._values[stamp] = value
        if len(self.stamps) > self.depth:
            del self._values[self.stamps.pop(0)]

    def latest(self) -> tuple[int, V] | None:
        """(stamp, value) of the newest stamp, or None."""
        if not self.stamps:
            return None
        stamp = self.stamps[-1]
        return stamp, self._values[stamp]

    def nearest(self, stamp: int, tolerance: float) -> tuple[int, V] | None:
        """(stamp, value) nearest ``stamp`` within ``tolerance`` (ns), or None.

        The nearest, not the first within tolerance: with stamps closer together than the
        tolerance (a driver stamping 1 us apart) that would be an older one.
        """
        stamps = self.stamps
        i = bisect.bisect_left(stamps, stamp)
        nearest: int | None = None
        if i < len(stamps) and stamps[i] - stamp <= tolerance:
            nearest = stamps[i]
        if i and stamp - stamps[i - 1] <= tolerance and (
                nearest is None or stamp - stamps[i - 1] < nearest - stamp):
            nearest = stamps[i - 1]
        return None if nearest is None else (nearest, self._values[nearest])


class WrenchPairing(Generic[V]):
    """Wrenches and waiting JointStates by stamp (integer nanoseconds).

    Parameters
    ----------
    depth : int
        Most wrenches kept, and most JointStates waiting (payloads of type V).
    """

    def __init__(self, depth: int) -> None:
        self.depth = depth
        self.wrenches: StampedBuffer[FloatArray] = StampedBuffer(depth)
        self._waiting_stamps: list[int] = []
        self._waiting: dict[int, V] = {}

    def __len__(self) -> int:
        """Number of JointStates waiting for their wrench."""
        return len(self._waiting_stamps)

    def latest(self) -> tuple[int, FloatArray] | None:
        """(stamp, wrench) of the newest wrench, or None."""
        return self.wrenches.latest()

    def add_wrench(self, stamp: int, wrench: FloatArray, tolerance: float
                   ) -> list[tuple[int, V, FloatArray]]:
        """Keep a wrench; return the waiting JointStates it completes.

        Returns
        -------
        list of (stamp, payload, wrench)
        """
        self.wrenches.add(stamp, wrench)
        first = bisect.bisect_left(self._waiting_stamps, stamp - tolerance)
        last = bisect.bisect_right(self._waiting_stamps, stamp + tolerance)
        matched = self._waiting_stamps[first:last]
        del self._waiting_stamps[first:last]
        return [(s, self._waiting.pop(s), wrench) for s in matched]

    def add_joint_state(self, stamp: int, payload: V, tolerance: float
                        ) -> tuple[FloatArray | None, list[tuple[int, V]]]:
        """The wrench nearest this stamp within tolerance, or None after putting the
        JointState to wait.

        Returns
        -------
        wrench : object or None
        dropped : list of (stamp, payload)
            Waiting JointStates pushed out because more than ``depth`` wait.
        """
        match = self.wrenches.nearest(stamp, tolerance)
        if match is not None:
            return match[1], []
        bisect.insort(self._waiting_stamps, stamp)
        self._waiting[stamp] = payload
        dropped: list[tuple[int, V]] = []
        while len(self._waiting_stamps) > self.depth:
            oldest = self._waiting_stamps.pop(0)
            dropped.append((oldest, self._waiting.pop(oldest)))
        return None, dropped

    def expire(self, is_stale: Callable[[int, V], bool]) -> list[tuple[int, V]]:
        """Let go of the oldest waiting JointStates while ``is_stale(stamp, payload)``.

        Returns
        -------
        list of (stamp, payload)
        """
        expired: list[tuple[int, V]] = []
        while self._waiting_stamps:
            stamp = self._waiting_stamps[0]
            if not is_stale(stamp, self._waiting[stamp]):
                break
            self._waiting_stamps.pop(0)
            expired.append((stamp, self._waiting.pop(stamp)))
        return expired


class SensorPairing(Generic[V]):
    """One optional sensor's readings, looked up for a JointState when it is solved.

    Parameters
    ----------
    depth : int
        Most readings kept.
    pairing : str
        ``stamped``: the reading whose stamp is nearest the JointState's, within
        ``tolerance``; ``latest``: the reading received last, if it arrived within
        ``tolerance`` of the JointState (steady clock: for a sensor whose stamps are not on
        the encoders' clock); ``off``: none (:data:`SENSOR_PAIRINGS`).
    tolerance : float
        s.
    """

    def __init__(self, depth: int, pairing: str = 'stamped', tolerance: float = 1e-3) -> None:
        if pairing not in SENSOR_PAIRINGS:
            raise ValueError(f'pairing must be one of {", ".join(SENSOR_PAIRINGS)}, '
                             f'got {pairing!r}')
        self.pairing = pairing
        self.tolerance = tolerance
        self.readings: StampedBuffer[V] = StampedBuffer(depth)
        # (arrival ns, value) of the reading received last
        self._last: tuple[int, V] | None = None

    def add(self, stamp: int, arrival: int, value: V) -> None:
        """Keep a reading (stamp and arrival, ns)."""
        self.readings.add(stamp, value)
        self._last = (arrival, value)

    def match(self, stamp: int, arrival: int) -> V | None:
        """The reading for a JointState of this stamp and arrival (ns), or None."""
        limit = self.tolerance * 1e9
        if self.pairing == 'stamped':
            match = self.readings.nearest(stamp, limit)
            return None if match is None else match[1]
        if self.pairing == 'latest' and self._last is not None and \
                abs(self._last[0] - arrival) <= limit:
            return self._last[1]
        return None
