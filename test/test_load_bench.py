"""The load benchmark's driver, end to end: a target in its own process, fed and timed."""

import numpy as np

from cdpr_fk_ros.ros import load_bench

from conftest import PAPER_YAML


def test_the_driver_feeds_a_target_and_times_every_pose_it_answers(domain_id):
    # 200 Hz for 1 s: a few seconds of the suite, and no claim about speed (the benchmark's
    # own business), only that the driver sends, takes and matches what it should.
    rows = {name: load_bench.run_target(name, 200.0, 1.0, domain_id, str(PAPER_YAML))
            for name in ('echo', 'fk_node')}
    for name, row in rows.items():
        assert row['target'] == name and row['sent'] == 200, row
        assert 0 < row['answered'] <= row['sent']
        assert row['share'] == row['answered'] / row['sent']
        latencies = row['latencies']
        assert len(latencies) == row['answered'] and (latencies > 0.0).all()
        assert np.isfinite([row['p50'], row['p99'], row['max']]).all()
        assert row['p50'] <= row['p99'] <= row['max']
        assert row['cpu_per_message'] > 0.0 and row['driver_cpu_per_message'] > 0.0
    # The echo node answers whatever reaches it: at 200 Hz, nearly every message.
    assert rows['echo']['share'] >= 0.9, rows['echo']
