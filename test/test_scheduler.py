"""Scheduler: freshness by stamp or by wait, stamp checks, the predictor's clock, pairing.

No ROS and no clock: every arrival and every "now" is given, in nanoseconds.
"""

import numpy as np
import pytest

from cdpr_fk_ros.ros.scheduler import Scheduler, STEP_SLEW, SUSPECT_FRACTION

MS = 1_000_000
US = 1_000
GRAVITY = np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0])
LENGTHS = np.ones(4)


def gravity_scheduler(max_age=0.01, **kwargs):
    warnings = []
    scheduler = Scheduler(100, GRAVITY, max_age=max_age, wrench_source='gravity',
                          warn=warnings.append, **kwargs)
    return scheduler, warnings


def feed(scheduler, stamps, arrivals):
    for stamp, arrival in zip(stamps, arrivals):
        scheduler.joint_state(stamp, ('header', stamp), LENGTHS, arrival)


def drain(scheduler, now):
    out = []
    while (m := scheduler.next(now)) is not None:
        out.append(m)
    return out


def accounted(scheduler):
    c = scheduler.counts
    return c['received'] == (c['handed out'] + c['rejected'] + len(scheduler)
                             + len(scheduler.pairing) + c['skipped stale'])


def test_good_stamps_stale_by_stamp_and_the_predictor_clock_is_the_stamp():
    scheduler, warnings = gravity_scheduler()
    stamps = [10_000 * MS + k * MS for k in range(30)]          # 1 kHz, sample times
    feed(scheduler, stamps, [k * 50 * US for k in range(30)])   # taken in a burst
    # Solved at once: no wait is over max_age; the stamps older than newest - 10 ms are.
    m = scheduler.next(now=2 * MS)
    assert m.stamp == stamps[19] and m.skipped == 19
    assert [m.time for m in drain(scheduler, 2 * MS)] == stamps[20:]
    assert m.time == m.stamp and m.header_stamp == ('header', m.stamp)
    assert scheduler.counts['skipped stale'] == 19
    assert scheduler.counts['skipped stale.waited'] == 0
    assert scheduler.counts['stamp suspect'] == 0 and not warnings


def test_stamps_a_microsecond_apart_go_stale_by_their_wait_and_the_arrival_clock():
    scheduler, warnings = gravity_scheduler()
    period = 333 * US                                            # 3 kHz
    stamps = [10_000 * MS + k * US for k in range(100)]
    arrivals = [k * period for k in range(100)]
    feed(scheduler, stamps, arrivals)
    now = arrivals[-1] + 1 * MS
    # By stamp every one is fresh (they span 99 us). On the arrival clock the 31 newest
    # are (30 intervals of 333 us: 9.99 ms); of those, 3 waited over 10 ms.
    handed = drain(scheduler, now)
    assert [m.arrival for m in handed] == [a for a in arrivals if now - a <= 10 * MS]
    assert len(handed) == 28                      # arrived at 23.976 ms and after
    assert scheduler.counts['skipped stale'] == 72
    assert scheduler.counts['skipped stale.waited'] == 3
    assert handed[0].skipped == 72 and handed[1].skipped == 0
    # Each stamp after the first is suspect, counted and logged.
    assert scheduler.counts['stamp suspect'] == 99
    assert 'arrival time' in warnings[0] and scheduler.counts['rejected'] == 0


def test_either_rule_is_enough_and_max_age_zero_keeps_all():
    stamps = [0, 1, 15 * MS, 16 * MS]
    # At 50 ms, max_age 10 ms: 0 is old by stamp alone (newest 16 ms), 1 by stamp and by
    # its wait (arrived at 30 ms), 15 ms by its wait alone, 16 ms by neither.
    for max_age, kept, waited in ((0.01, stamps[3:], 1), (0.0, stamps, 0)):
        scheduler, _ = gravity_scheduler(max_age)
        feed(scheduler, stamps, [45 * MS, 30 * MS, 30 * MS, 49 * MS])
        assert [m.stamp for m in drain(scheduler, 50 * MS)] == kept
        assert scheduler.counts['skipped stale'] == 4 - len(kept)
        assert scheduler.counts['skipped stale.waited'] == waited


def test_the_newest_is_answered_however_long_it_waited():
    scheduler, _ = gravity_scheduler()
    feed(scheduler, [k * US for k in range(5)], [k * MS for k in range(5)])
    assert [m.stamp for m in drain(scheduler, 100 * MS)] == [4 * US]
    assert scheduler.counts['skipped stale.waited'] == 4


def test_the_predictor_clock_advances_by_the_mean_arrival_interval_for_suspect_stamps():
    scheduler, _ = gravity_scheduler(max_age=0.0)
    period = 1 * MS
    # Delivered in bursts of 4 (a busy executor), 1 kHz on average; stamps 1 us apart.
    arrivals = [(k // 4) * 4 * period + (k % 4) * 10 * US for k in range(200)]
    stamps = [5_000 * MS + k * US for k in range(200)]
    feed(scheduler, stamps, arrivals)
    times = np.array([m.time for m in drain(scheduler, arrivals[-1])])
    steps = np.diff(times)
    # Once the window is full of bursts, each step is the mean interval: about 1 ms, not
    # the 10 us or 3 ms the bursts would give.
    assert np.all(np.abs(steps[64:] - period) < 0.1 * period)
    assert times[0] == stamps[0]


def test_a_stall_changes_the_arrival_clock_step_gradually():
    scheduler, _ = gravity_scheduler(max_age=0.0)
    # 1 kHz with one 50 ms stall: it enters the mean's window, and leaves it 1 s later.
    arrivals = [k * MS + (50 * MS if k >= 100 else 0) for k in range(1500)]
    feed(scheduler, [k * US for k in range(1500)], arrivals)
    steps = np.diff([m.time for m in drain(scheduler, arrivals[-1])])
    ratios = steps[1:] / steps[:-1]
    assert np.all(ratios <= 1.0 + STEP_SLEW + 1e-6) and np.all(ratios >= 1.0 - STEP_SLEW - 1e-6)
    assert abs(steps[-1] - MS) < 0.01 * MS                   # back at the rate after it


def test_a_backlog_taken_at_once_after_a_stall_is_dropped_with_suspect_stamps_too():
    # 3 kHz, stamps 1 us apart, caught up for 1 s; then the process stalls for 0.3 s and
    # takes the 900 messages that came meanwhile in one burst (1 us apart): their waits in
    # the node are all short, their stamps all close. On the arrival clock (a mean interval
    # per message received) the burst spans 0.3 s: only its newest 10 ms are fresh.
    scheduler, _ = gravity_scheduler()
    period = 333_333
    for k in range(3000):
        scheduler.joint_state(k * US, None, LENGTHS, k * period)
        assert scheduler.next(k * period).stamp == k * US
    end = 3900 * period
    for k in range(3000, 3900):
        scheduler.joint_state(k * US, None, LENGTHS, end + (k - 3000) * US)
    now = end + 900 * US
    first = scheduler.next(now)
    assert first.stamp >= (3900 - 31) * US and first.skipped >= 868
    assert len(drain(scheduler, now)) <= 30


def test_a_skip_is_still_a_gap_on_the_arrival_clock():
    scheduler, _ = gravity_scheduler(max_age=0.0)
    feed(scheduler, [k * US for k in range(50)], [k * MS for k in range(50)])
    kept = drain(scheduler, 50 * MS)
    gap = kept[40].time - kept[30].time           # 10 messages later: 10 intervals
    assert gap == pytest.approx(10 * MS, rel=1e-6)


def test_trusted_then_suspect_then_trusted_stamps_keep_one_clock():
    scheduler, _ = gravity_scheduler(max_age=0.0)
    stamps = [k * MS for k in range(10)] + [9 * MS + k for k in range(1, 11)] + \
        [9 * MS + 10 + k * MS for k in range(1, 11)]
    feed(scheduler, stamps, [k * MS for k in range(30)])
    times = [m.time for m in drain(scheduler, 30 * MS)]
    assert times[:10] == stamps[:10]
    assert np.all(np.diff(times) > 0.5 * MS)                # no bunch, no jump
    assert np.all(np.abs(np.diff(times) - MS) < 0.01 * MS)
    assert scheduler.counts['stamp suspect'] == 10


def test_a_stamp_advancing_a_tenth_of_the_interval_is_trusted():
    scheduler, _ = gravity_scheduler(max_age=0.0)
    step = round(SUSPECT_FRACTION * MS)
    feed(scheduler, [k * step for k in range(10)], [k * MS for k in range(10)])
    assert scheduler.counts['stamp suspect'] == 0
    feed(scheduler, [10 * step], [10 * MS])                  # a tenth exactly: trusted
    assert scheduler.counts['stamp suspect'] == 0
    feed(scheduler, [11 * step - 1], [11 * MS])               # 1 ns less: suspect
    assert scheduler.counts['stamp suspect'] == 1


def test_repeated_and_backward_stamps_are_rejected_and_counted():
    scheduler, warnings = gravity_scheduler()
    feed(scheduler, [5 * MS, 5 * MS, 4 * MS, 6 * MS], [0, MS, 2 * MS, 3 * MS])
    assert scheduler.counts['rejected'] == scheduler.counts['rejected.stamp'] == 2
    assert scheduler.counts['stamp repeated'] == 1
    assert scheduler.counts['stamp backwards'] == 1
    assert 'repeats' in warnings[0] and 'goes backwards' in warnings[1]
    assert [m.stamp for m in drain(scheduler, 3 * MS)] == [5 * MS, 6 * MS]


def test_stamped_wrenches_pair_wait_and_expire_by_wait_or_stamp():
    warnings = []
    scheduler = Scheduler(10, GRAVITY, max_age=0.0, wrench_source='stamped',
                          stamp_tolerance=1e-4, wrench_timeout=0.5, warn=warnings.append)
    w1, w2 = GRAVITY + 1.0, GRAVITY + 2.0
    assert not scheduler.wrench(1000 * MS, w1)
    assert scheduler.joint_state(1000 * MS, None, LENGTHS, 0)       # wrench first
    assert not scheduler.joint_state(1001 * MS, None, LENGTHS, MS)  # waits
    assert len(scheduler.pairing) == 1
    assert scheduler.wrench(1001 * MS, w2)                            # completes it
    assert [m.wrench.tolist() for m in drain(scheduler, MS)] == [w1.tolist(), w2.tolist()]
    # One waits; nothing newer comes: it expires by its wait on the steady clock.
    scheduler.joint_state(1002 * MS, None, LENGTHS, 2 * MS)
    scheduler.expire(now=2 * MS + 400 * MS)
    assert len(scheduler.pairing) == 1
    scheduler.expire(now=2 * MS + 501 * MS)
    assert len(scheduler.pairing) == 0 and scheduler.counts['rejected.wrench'] == 1
    # Another waits; a newer wrench's stamp is 0.6 s later: it expires by stamp.
    scheduler.joint_state(1003 * MS, None, LENGTHS, 600 * MS)
    scheduler.wrench(1603 * MS, w1)
    scheduler.expire(now=601 * MS)
    assert scheduler.counts['rejected.wrench'] == 2
    # Not finite: refused, counted apart from the JointStates.
    assert not scheduler.wrench(1700 * MS, np.full(6, np.nan))
    assert scheduler.counts['wrench rejected'] == 1
    assert 'not finite' in scheduler.last_rejection


def test_latest_and_gravity_wrench_sources():
    scheduler = Scheduler(10, GRAVITY, max_age=0.0, wrench_source='latest',
                          wrench_timeout=0.5)
    assert not scheduler.joint_state(1000 * MS, None, LENGTHS, 0)
    assert scheduler.counts['rejected.wrench'] == 1
    scheduler.wrench(1000 * MS, GRAVITY + 1.0)
    assert scheduler.joint_state(1400 * MS, None, LENGTHS, MS)
    assert not scheduler.joint_state(1600 * MS, None, LENGTHS, 2 * MS)
    assert scheduler.next(2 * MS).wrench.tolist() == (GRAVITY + 1.0).tolist()
    scheduler.wrench_source = 'gravity'                       # a live parameter
    assert scheduler.joint_state(1700 * MS, None, LENGTHS, 3 * MS)
    assert scheduler.next(3 * MS).wrench is GRAVITY
    with pytest.raises(ValueError, match="wrench_source must be one of .*got 'imu'"):
        Scheduler(10, GRAVITY, wrench_source='imu')


def test_every_joint_state_is_accounted_for():
    rng = np.random.default_rng(3)
    scheduler = Scheduler(5, GRAVITY, max_age=0.002, wrench_source='stamped',
                          stamp_tolerance=0.0, wrench_timeout=0.01)
    handed = 0
    now = 0
    for _ in range(2000):
        now += int(rng.integers(0, 400 * US))
        stamp = int(rng.integers(0, 50)) * 100 * US
        kind = rng.integers(0, 4)
        if kind == 0:
            scheduler.wrench(stamp, GRAVITY)
        elif kind == 1:
            scheduler.joint_state(stamp, None, LENGTHS, now)
        elif kind == 2:
            scheduler.unreadable('joint_states rejected: names')
        elif scheduler.next(now) is not None:
            handed += 1
        if rng.random() < 0.1:
            scheduler.expire(now)
    scheduler.counts['handed out'] = handed
    assert scheduler.counts['received'] > 500 and scheduler.counts['skipped stale'] > 0
    assert accounted(scheduler)
