"""Pairing each JointState with the wrench of its stamp (no messages here, only stamps).

Both streams are kept sorted by stamp, bounded by ``depth``; each message costs a
bisection, whatever is waiting. A JointState whose wrench has not come waits until
:meth:`WrenchPairing.expire` lets it go.
"""

import bisect


class WrenchPairing:
    """Wrenches and waiting JointStates by stamp (integer nanoseconds).

    Parameters
    ----------
    depth : int
        Most wrenches kept, and most JointStates waiting.
    """

    def __init__(self, depth):
        self.depth = depth
        self._wrench_stamps = []
        self._wrenches = {}
        self._waiting_stamps = []
        self._waiting = {}

    def __len__(self):
        """Number of JointStates waiting for their wrench."""
        return len(self._waiting_stamps)

    def latest(self):
        """(stamp, wrench) of the newest wrench, or None."""
        if not self._wrench_stamps:
            return None
        stamp = self._wrench_stamps[-1]
        return stamp, self._wrenches[stamp]

    def add_wrench(self, stamp, wrench, tolerance):
        """Keep a wrench; return the waiting JointStates it completes.

        Returns
        -------
        list of (stamp, payload, wrench)
        """
        if stamp not in self._wrenches:
            bisect.insort(self._wrench_stamps, stamp)
        self._wrenches[stamp] = wrench
        if len(self._wrench_stamps) > self.depth:
            # The oldest goes, which may be this one (older than every wrench kept).
            del self._wrenches[self._wrench_stamps.pop(0)]
        first = bisect.bisect_left(self._waiting_stamps, stamp - tolerance)
        last = bisect.bisect_right(self._waiting_stamps, stamp + tolerance)
        matched = self._waiting_stamps[first:last]
        del self._waiting_stamps[first:last]
        return [(s, self._waiting.pop(s), wrench) for s in matched]

    def add_joint_state(self, stamp, payload, tolerance):
        """The wrench nearest this stamp within tolerance, or None after putting the
        JointState to wait.

        Returns
        -------
        wrench : object or None
        dropped : list of (stamp, payload)
            Waiting JointStates pushed out because more than ``depth`` wait.
        """
        # The nearest wrench within tolerance: stamps closer together than the tolerance
        # (a driver stamping 1 us apart) would otherwise pair with an older one.
        stamps = self._wrench_stamps
        i = bisect.bisect_left(stamps, stamp)
        nearest = None
        if i < len(stamps) and stamps[i] - stamp <= tolerance:
            nearest = stamps[i]
        if i and stamp - stamps[i - 1] <= tolerance and (
                nearest is None or stamp - stamps[i - 1] < nearest - stamp):
            nearest = stamps[i - 1]
        if nearest is not None:
            return self._wrenches[nearest], []
        bisect.insort(self._waiting_stamps, stamp)
        self._waiting[stamp] = payload
        dropped = []
        while len(self._waiting_stamps) > self.depth:
            oldest = self._waiting_stamps.pop(0)
            dropped.append((oldest, self._waiting.pop(oldest)))
        return None, dropped

    def expire(self, is_stale):
        """Let go of the oldest waiting JointStates while ``is_stale(stamp, payload)``.

        Returns
        -------
        list of (stamp, payload)
        """
        expired = []
        while self._waiting_stamps:
            stamp = self._waiting_stamps[0]
            if not is_stale(stamp, self._waiting[stamp]):
                break
            self._waiting_stamps.pop(0)
            expired.append((stamp, self._waiting.pop(stamp)))
        return expired
