"""1e5 mapping calls in a loop leave the memory flat."""

import gc
import tracemalloc

import numpy as np

import impmap


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_memory_flat_over_1e5_calls():
    arm = impmap.fum_scara()
    g = impmap.CartesianGains([10.0, 10.0], [100.0, 100.0], [100.0, 100.0])
    q = np.array([0.1, 1.2])
    qd = np.array([0.3, -0.1])
    f = np.array([1.0, -5.0])
    methods = ("smm", "cct", "ldmm")
    for i in range(10_000):  # warm up allocator pools
        impmap.map_to_joint(methods[i % 3], arm, q, qd, f, g)
    gc.collect()
    tracemalloc.start()
    before_py = tracemalloc.get_traced_memory()[0]
    before_rss = rss_bytes()
    for i in range(100_000):
        r = impmap.map_to_joint(methods[i % 3], arm, q, qd, f, g)
        if i % 1000 == 0:
            arm.kinematics(q, qd, f)
            impmap.map_to_cartesian(methods[i % 3], arm, q, qd, f, r)
    del r
    gc.collect()
    after_py = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    after_rss = rss_bytes()
    assert after_py - before_py < 64 * 1024, (before_py, after_py)
    assert after_rss - before_rss < 4 * 1024 * 1024, (before_rss, after_rss)


def test_batch_memory_is_released():
    arm = impmap.fum_scara()
    g = impmap.CartesianGains([10.0, 10.0], [100.0, 100.0], [100.0, 100.0])
    q = np.random.default_rng(0).uniform(-1, 1, (200_000, 2))
    impmap.map_to_joint("ldmm", arm, q, None, None, g)
    gc.collect()
    before = rss_bytes()
    for _ in range(20):
        impmap.map_to_joint("ldmm", arm, q, None, None, g)
    gc.collect()
    # each call allocates 3 x 200k x 4 doubles = 19 MB; 20 calls kept alive would be 380 MB
    assert rss_bytes() - before < 40 * 1024 * 1024
