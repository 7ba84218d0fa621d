"""WrenchPairing: stamps matched within tolerance, waits bounded, expiry in order."""

from cdpr_fk_ros.ros.pairing import WrenchPairing


def test_wrench_first_then_joint_state_within_tolerance():
    pairing = WrenchPairing(depth=3)
    assert pairing.add_wrench(1000, 'w1', tolerance=10) == []
    assert pairing.add_joint_state(1005, 'j', tolerance=10) == ('w1', [])
    assert pairing.add_joint_state(1020, 'k', tolerance=10) == (None, [])
    assert len(pairing) == 1


def test_joint_state_first_waits_for_its_wrench():
    pairing = WrenchPairing(depth=3)
    assert pairing.add_joint_state(2000, 'a', tolerance=0) == (None, [])
    assert pairing.add_joint_state(3000, 'b', tolerance=0) == (None, [])
    assert pairing.add_wrench(3000, 'w3', tolerance=0) == [(3000, 'b', 'w3')]
    assert pairing.add_wrench(2000, 'w2', tolerance=0) == [(2000, 'a', 'w2')]
    assert len(pairing) == 0
    assert pairing.latest() == (3000, 'w3')


def test_waiting_is_bounded_and_expires_oldest_first():
    pairing = WrenchPairing(depth=2)
    pairing.add_joint_state(1, 'a', 0)
    pairing.add_joint_state(2, 'b', 0)
    assert pairing.add_joint_state(3, 'c', 0) == (None, [(1, 'a')])
    assert pairing.expire(lambda stamp, payload: stamp < 3) == [(2, 'b')]
    assert len(pairing) == 1
    for stamp in range(10):
        pairing.add_wrench(stamp, stamp, 0)
    assert len(pairing.wrenches) == 2 and pairing.latest() == (9, 9)


def test_the_nearest_wrench_within_tolerance_is_paired():
    pairing = WrenchPairing(depth=10)
    for stamp in (1000, 1001, 1002, 1003):                  # stamps 1 apart, tolerance 100
        pairing.add_wrench(stamp, f'w{stamp}', tolerance=100)
    assert pairing.add_joint_state(1002, 'j', tolerance=100) == ('w1002', [])
    assert pairing.add_joint_state(1090, 'k', tolerance=100) == ('w1003', [])
    assert pairing.add_joint_state(999, 'l', tolerance=100) == ('w1000', [])


def test_a_wrench_older_than_every_one_kept_still_completes_its_joint_state():
    pairing = WrenchPairing(depth=2)
    pairing.add_wrench(10, 'w10', 0)
    pairing.add_wrench(11, 'w11', 0)
    assert pairing.add_joint_state(5, 'j', 0) == (None, [])
    assert pairing.add_wrench(5, 'w5', 0) == [(5, 'j', 'w5')]
    assert pairing.latest() == (11, 'w11') and pairing.wrenches.stamps == [10, 11]
