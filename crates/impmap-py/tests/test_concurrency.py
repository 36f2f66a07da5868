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
    # The machine may be shared with builds: measure up to five times and require one clear
    # win (with the GIL held the ratio would be about 1; on two idle cores it is about 0.55).
    for attempt in range(5):
        sequential, parallel = measure(3)
        results.append((round(sequential, 3), round(parallel, 3)))
        if parallel < 0.85 * sequential:
            return
        time.sleep(0.5 * (attempt + 1))
    load = os.getloadavg()
    raise AssertionError(
        f"two threads were not faster than sequential ((sequential, parallel) s: {results}; load average {load})"
    )
