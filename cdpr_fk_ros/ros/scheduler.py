"""The estimator node's scheduling, without ROS: which measurement is solved next, and when.

The node converts each message and hands it here with its arrival time; this module checks
the stamps, pairs each JointState with its wrench, queues the complete measurements, picks
the next one to solve, pairs it with the optional sensors' readings (IMU, load cells, swivel
encoders; :class:`~.pairing.SensorPairing`) as it hands it out, and counts what became of
every message. An optional sensor never holds a measurement up: a reading that has not come
when its JointState is handed out is left out of that solve. Times are integers in
nanoseconds: stamps (the messages' header stamps) and arrival times (the node's steady
clock when it took the message). Nothing here reads a clock, so a test can play any timing.

Freshness. A queued measurement is stale, and skipped, when either

- its stamp is more than ``max_age`` older than the newest JointState stamp received, or
  its ``time`` (the predictor's clock, below) is more than ``max_age`` older than the
  newest JointState's, or
- it has waited in the node more than ``max_age`` since it arrived (steady clock), and a
  newer measurement is queued.

Either is enough: the first lets the node drop a backlog the moment fresher data arrive,
the second keeps it from solving a backlog whose stamps say little about time (a driver
that stamps with a counter, a clock of coarse resolution). The newest queued measurement
is never stale by its wait: it is the freshest the node has, and skipping it would leave
the node nothing to answer with (an executor busy with other nodes can hold a message
longer than ``max_age`` at a low rate). The ``time`` rule is the stamp rule while stamps are
trusted; with suspect stamps it is what drops a backlog that the process took all at once
after a stall, whose waits in the node are all short.

Stamps. A JointState stamp that repeats or goes backwards is rejected. One that advances
by less than :data:`SUSPECT_FRACTION` of the mean arrival interval is accepted but counted
as suspect, and the
predictor's clock does not trust it: each measurement carries a ``time`` for the warm
start's predictor that advances by the stamp's advance when the stamp is trusted, and by
the mean arrival interval when it is not (slew-limited, :data:`STEP_SLEW`). The mean, not
the arrival itself: an executor busy with a solve takes the messages that came meanwhile
in a burst, a few microseconds apart, which the predictor would take for gaps and bunches
the data do not have. Every JointState received advances it, so skipped ones are still a
gap. With trusted stamps only, ``time`` is the stamp.

The mean arrival interval is taken over the last :data:`ARRIVAL_WINDOW` JointStates that
came within :data:`ARRIVAL_HORIZON`: as long as the window is longer than a burst, the
burst does not change it (the messages were sent at the rate, whenever they were taken),
and after a pause in the stream the pause soon leaves it.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Mapping
import dataclasses
import math
from typing import Any, cast

from ..typing_ import FloatArray
from .pairing import SensorPairing, WrenchPairing

#: A stamp advancing by less than this fraction of the mean arrival interval is suspect.
SUSPECT_FRACTION = 0.1
#: Most JointStates, and the longest time, over which the mean arrival interval is taken
#: (longer than ``input_depth``'s default of 1000: a burst of a full reader history leaves
#: the mean as it was).
ARRIVAL_WINDOW = 1024
ARRIVAL_HORIZON = 1_000_000_000      # ns
#: Largest relative change of the predictor clock's step from one suspect stamp to the next:
#: a rate change is followed within some 40 messages (1.0625 ** 40 = 11).
STEP_SLEW = 1.0 / 16.0
#: Suspect stamps are passed to ``warn`` once in this many (formatting one costs more than
#: the rest of the message's scheduling).
SUSPECT_WARNING_EVERY = 1000
WRENCH_SOURCES = ('stamped', 'latest', 'gravity')


@dataclasses.dataclass(slots=True)
class Measurement:
    """One JointState on its way to a solve.

    Attributes
    ----------
    stamp : int
        Header stamp, ns.
    header_stamp : object
        The message's stamp as it came (builtin_interfaces/Time), passed to the outputs.
    lengths : ndarray, shape (m,)
        Actuated cable lengths, m, robot order.
    arrival : int
        Steady clock when the node took the JointState, ns.
    time : int
        The predictor's clock, ns: the stamp while stamps are trusted (module docstring).
    wrench : ndarray, shape (6,), or None
        [f; tau], N and N m; None while it waits for its wrench.
    skipped : int
        Measurements skipped as stale since the previous one handed out by
        :meth:`Scheduler.next`.
    swivels : ndarray, shape (m,), or None
        Swivel angles the JointState itself carried (entries named by
        ``robot.swivel_names``), rad, NaN where absent; None: none.
    sensors : dict or None
        Set by :meth:`Scheduler.next`: sensor kind -> its paired reading, or None when none
        was paired.
    """

    stamp: int
    header_stamp: Any
    lengths: FloatArray
    arrival: int
    time: int
    wrench: FloatArray | None = None
    skipped: int = 0
    swivels: FloatArray | None = None
    sensors: dict[str, Any] | None = None


class Scheduler:
    """Stamps checked, wrenches paired, measurements queued and picked, all counted.

    Parameters
    ----------
    depth : int
        Most wrenches kept and most JointStates waiting for theirs (``input_depth``).
    gravity_wrench : ndarray, shape (6,)
        The wrench of ``wrench_source`` gravity, N and N m.
    max_age : float
        s; 0: every measurement is solved, however late.
    wrench_source : str
        ``stamped``, ``latest`` or ``gravity`` (:data:`WRENCH_SOURCES`).
    stamp_tolerance, wrench_timeout : float
        s, as the node parameters of those names.
    warn : callable(str), optional
        Called with the message of each rejection, and of one suspect stamp in
        :data:`SUSPECT_WARNING_EVERY` (the node logs them, throttled).
    sensors : dict, optional
        Optional sensor kind (``imu``, ``loads``, ``swivels``) -> (pairing, tolerance s),
        as :class:`~.pairing.SensorPairing` takes them; kinds absent are not paired.

    Attributes
    ----------
    counts : collections.Counter
        What became of the messages: ``received``, ``rejected`` and ``rejected.<kind>``
        (``names``, ``stamp``, ``wrench``; the node adds ``measurement``), ``stamp
        repeated``, ``stamp backwards``, ``stamp suspect``, ``skipped stale`` and ``skipped
        stale.waited`` (those skipped for their wait alone), ``wrench rejected``; per
        optional sensor kind, ``<kind> paired`` and ``<kind> missing`` (measurements handed
        out with or without one of its readings). The node keeps its own counts in the same
        Counter (``<kind> received`` and ``<kind> rejected`` among them).
    pending : list of Measurement
        Complete measurements not yet handed out.
    pairing : WrenchPairing
        JointStates waiting for their wrench, and the wrenches kept.
    sensors : dict
        Kind -> :class:`~.pairing.SensorPairing`.
    """

    def __init__(self, depth: int, gravity_wrench: FloatArray, max_age: float = 0.01,
                 wrench_source: str = 'stamped', stamp_tolerance: float = 1e-4,
                 wrench_timeout: float = 0.5, warn: Callable[[str], None] | None = None,
                 sensors: Mapping[str, tuple[str, float]] | None = None) -> None:
        if wrench_source not in WRENCH_SOURCES:
            raise ValueError(f'wrench_source must be one of {", ".join(WRENCH_SOURCES)}, '
                             f'got {wrench_source!r}')
        self.gravity_wrench = gravity_wrench
        self.max_age = max_age
        self.wrench_source = wrench_source
        self.stamp_tolerance = stamp_tolerance
        self.wrench_timeout = wrench_timeout
        self.warn: Callable[[str], None] = warn or (lambda message: None)
        self.counts: collections.Counter[str] = collections.Counter()
        self.last_rejection = ''
        self.pending: list[Measurement] = []
        self.pairing: WrenchPairing[Measurement] = WrenchPairing(depth)
        self.sensors: dict[str, SensorPairing[Any]] = {
            kind: SensorPairing(depth, pairing, tolerance)
            for kind, (pairing, tolerance) in (sensors or {}).items()}
        self.last_stamp: int | None = None      # newest JointState stamp accepted, ns
        self.newest_stamp = 0           # newest stamp of either input, ns
        self._skipped = 0               # stale ones skipped since the last handed out
        self._arrivals: collections.deque[int] = collections.deque(maxlen=ARRIVAL_WINDOW)
        self._time: int | None = None   # predictor's clock at the last accepted, ns
        self._step: float | None = None     # its last step for a suspect stamp, ns

    def __len__(self) -> int:
        """Measurements queued, complete, waiting for their solve."""
        return len(self.pending)

    def reject(self, kind: str, message: str) -> None:
        """Count a JointState that gets no pose, by ``kind``, and pass ``message`` on."""
        self.counts['rejected'] += 1
        self.counts['rejected.' + kind] += 1
        self.last_rejection = message
        self.warn(message)

    def unreadable(self, message: str) -> None:
        """A JointState that could not be read (names): received and rejected."""
        self.counts['received'] += 1
        self.reject('names', message)

    def mean_arrival_interval(self) -> float | None:
        """Mean time between the last :data:`ARRIVAL_WINDOW` JointStates, ns; None before
        two have come."""
        arrivals = self._arrivals
        count = len(arrivals)
        return (arrivals[-1] - arrivals[0]) / (count - 1) if count > 1 else None

    def latest_wrench(self) -> tuple[int, FloatArray] | None:
        """(stamp ns, wrench) of the newest wrench received, or None."""
        return self.pairing.latest()

    # -- inputs ---------------------------------------------------------------------------

    def wrench(self, stamp: int, wrench: FloatArray) -> bool:
        """Take a wrench (stamp ns, shape (6,)); return True when a measurement was queued."""
        if not all(map(math.isfinite, wrench.tolist())):
            self.counts['wrench rejected'] += 1
            self.last_rejection = f'wrench rejected: not finite {wrench.tolist()}'
            self.warn(self.last_rejection)
            return False
        self.newest_stamp = max(self.newest_stamp, stamp)
        matched = self.pairing.add_wrench(stamp, wrench, self.stamp_tolerance * 1e9)
        for _, measurement, match in matched:
            measurement.wrench = match
            self.pending.append(measurement)
        return bool(matched)

    def sensor(self, kind: str, stamp: int, arrival: int, value: object) -> None:
        """Keep an optional sensor's reading (``kind`` among :attr:`sensors`; stamp and
        arrival ns; ``value`` whatever the node pairs), for the measurements handed out
        from now on."""
        self.sensors[kind].add(stamp, arrival, value)

    def joint_state(self, stamp: int, header_stamp: Any, lengths: FloatArray, arrival: int,
                    swivels: FloatArray | None = None) -> bool:
        """Take a JointState (read: stamp ns, lengths (m,), and the swivel angles it carried,
        (m,) or None) that arrived at ``arrival`` ns.

        Returns
        -------
        bool
            True when a measurement was queued (this one, complete).
        """
        self.counts['received'] += 1
        arrivals = self._arrivals
        arrivals.append(arrival)
        while arrival - arrivals[0] > ARRIVAL_HORIZON and len(arrivals) > 2:
            arrivals.popleft()
        last = self.last_stamp
        if last is not None and stamp <= last:
            what = 'repeats' if stamp == last else 'goes backwards'
            self.counts['stamp repeated' if stamp == last else 'stamp backwards'] += 1
            self.reject('stamp', f'joint_states rejected: stamp {stamp * 1e-9:.9f} s {what} '
                        f'(last {last * 1e-9:.9f} s)')
            return False
        self.last_stamp = stamp
        if stamp > self.newest_stamp:
            self.newest_stamp = stamp
        self._time = stamp if last is None else self._predictor_time(stamp, last)
        measurement = Measurement(stamp, header_stamp, lengths, arrival, self._time,
                                  swivels=swivels)
        source = self.wrench_source
        if source == 'gravity':
            measurement.wrench = self.gravity_wrench
        elif source == 'latest':
            latest = self.pairing.latest()
            if latest is None or stamp - latest[0] > self.wrench_timeout * 1e9:
                self.reject('wrench', 'joint_states rejected: no wrench within '
                            f'wrench_timeout = {self.wrench_timeout:g} s')
                return False
            measurement.wrench = latest[1]
        else:
            match, dropped = self.pairing.add_joint_state(stamp, measurement,
                                                          self.stamp_tolerance * 1e9)
            for old, _ in dropped:
                self.reject('wrench', f'joint_states at {old * 1e-9:.9f} s rejected: no '
                            'wrench with its stamp before input_depth newer messages')
            if match is None:
                return False
            measurement.wrench = match
        self.pending.append(measurement)
        return True

    def _predictor_time(self, stamp: int, last: int) -> int:
        """The predictor's clock for an accepted JointState (stamp after ``last``), ns."""
        advance = stamp - last
        arrivals = self._arrivals
        count = len(arrivals)
        # Set: a JointState was accepted before this one.
        time = cast(int, self._time)
        if count < 2:
            return time + advance
        interval = (arrivals[-1] - arrivals[0]) / (count - 1)
        if advance >= SUSPECT_FRACTION * interval:
            self._step = None
            return time + advance
        # The mean, slew-limited: a stall entering or leaving the window would otherwise
        # change the step at once, which the predictor would take for a gap or a reversal.
        step = self._step
        self._step = step = interval if step is None else \
            min(max(interval, step * (1.0 - STEP_SLEW)), step * (1.0 + STEP_SLEW))
        self.counts['stamp suspect'] += 1
        if self.counts['stamp suspect'] % SUSPECT_WARNING_EVERY != 1:
            return time + round(step)
        self.warn(f'joint_states stamp {stamp * 1e-9:.9f} s advances by {advance * 1e-9:.3g} '
                  f's, under {SUSPECT_FRACTION:g} of the mean arrival interval '
                  f'{interval * 1e-9:.3g} s: freshness and the predictor use arrival time')
        return time + round(step)

    def expire(self, now: int) -> None:
        """Reject the JointStates that waited ``wrench_timeout`` for their wrench.

        The wait is measured in stamps (newer messages have come) or on the steady clock
        (``now``, ns; nothing has come), whichever ends first.
        """
        if not len(self.pairing):
            return
        timeout = self.wrench_timeout
        limit = timeout * 1e9
        for stamp, _ in self.pairing.expire(
                lambda stamp, measurement: self.newest_stamp - stamp > limit
                or now - measurement.arrival > limit):
            self.reject('wrench', f'joint_states at {stamp * 1e-9:.9f} s rejected: no '
                        f'wrench with its stamp within wrench_timeout = {timeout:g} s')

    # -- output ---------------------------------------------------------------------------

    def next(self, now: int) -> Measurement | None:
        """The oldest fresh measurement, removed from the queue, or None; the stale are
        dropped and counted (module docstring). ``now``: the steady clock, ns."""
        pending = self.pending
        if not pending:
            return None
        if self.max_age > 0:
            age = self.max_age * 1e9
            # Both set: a measurement is queued.
            oldest_stamp = cast(int, self.last_stamp) - age
            oldest_time = cast(int, self._time) - age
            if len(pending) == 1:               # the newest: not stale by its wait
                if pending[0].stamp < oldest_stamp or pending[0].time < oldest_time:
                    self._skip(1, 0)
                    self.pending = []
                    return None
            else:
                oldest_arrival = now - age
                newest = max([m.stamp for m in pending])
                fresh: list[Measurement] = []
                waited = 0
                for m in pending:
                    if m.stamp < oldest_stamp or m.time < oldest_time:
                        continue
                    if m.arrival < oldest_arrival and m.stamp != newest:
                        waited += 1
                        continue
                    fresh.append(m)
                if len(fresh) < len(pending):
                    self._skip(len(pending) - len(fresh), waited)
                    self.pending = pending = fresh
                if not pending:
                    return None
        if len(pending) > 1:
            pending.sort(key=lambda m: m.stamp)
        measurement = pending.pop(0)
        measurement.skipped, self._skipped = self._skipped, 0
        if self.sensors:
            found: dict[str, Any] = {}
            measurement.sensors = found
            for kind, sensor in self.sensors.items():
                found[kind] = reading = sensor.match(measurement.stamp, measurement.arrival)
                self.counts[kind + (' missing' if reading is None else ' paired')] += 1
        return measurement

    def _skip(self, stale: int, waited: int) -> None:
        """Count ``stale`` measurements skipped, ``waited`` of them for their wait alone."""
        self._skipped += stale
        self.counts['skipped stale'] += stale
        if waited:
            self.counts['skipped stale.waited'] += waited
