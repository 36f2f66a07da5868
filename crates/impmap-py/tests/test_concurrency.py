"""simulate() releases the GIL: another Python thread runs meanwhile, and on this 2-core
machine two simulations in two threads take less wall time than one after the other."""

import os
import threading
import time

import impmap


def test_python_runs_while_simulate_runs():
    done = threading.Event()
    ticks = 0

    def sim():
        for _ in range(3):
            impmap.simulate()
        done.set()

    t = threading.Thread(target=sim)
    t.start()
    # Counts while the simulations run; with the GIL held the loop would not advance.
    while not done.is_set():
        ticks += 1
        time.sleep(0)
    t.join()
    assert ticks > 1000, ticks


def measure(runs: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    for _ in range(2 * runs):
        impmap.simulate()
    sequential = time.perf_counter() - t0

    def work():
        for _ in range(runs):
            impmap.simulate()

    threads = [threading.Thread(target=work) for _ in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    parallel = time.perf_counter() - t0
    return sequential, parallel


def test_two_threads_are_faster_than_sequential():
    if (os.cpu_count() or 1) < 2:
        import pytest

        pytest.skip("needs two cores")
    impmap.simulate()  # warm up
    results = []
    # The machine is shared: measure up to three times and require one clear win.
    for _ in range(3):
        sequential, parallel = measure(3)
        results.append((sequential, parallel))
        if parallel < 0.85 * sequential:
            return
    raise AssertionError(f"two threads were not faster than sequential (s, s): {results}")
